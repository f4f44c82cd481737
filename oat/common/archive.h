#pragma once

/// One field list per options struct, in the pattern of Drake's `Serialize(Archive*)`: a
/// struct names each of its fields once, with the constraints a single field must meet,
///
///     struct MetricOptions {
///       MetricKind kind = MetricKind::kTrace;
///       bool marginal = false;
///       double log_det_epsilon = 1e-9;
///
///       template <typename Archive>
///       void Serialize(Archive* a) {
///         a->Visit("kind", &kind);
///         a->Visit("marginal", &marginal);
///         a->Visit("log_det_epsilon", &log_det_epsilon, NonNegative());
///       }
///     };
///
/// and that one list drives everything that needs the fields, so nothing drifts:
/// ValidateFields (here) checks the constraints and names the field ("metric.log_det_epsilon
/// = -1: must be >= 0"); ReadYaml and WriteYaml (oat/common/yaml_archive.h) read strictly
/// (unknown keys are errors) and write every field, which is the resolved configuration
/// every run records; FieldNames lists the fields for the tests and the documentation of
/// defaults (`oat defaults`). Checks that involve several fields stay in the struct's
/// `Validate()`, which calls ValidateFields first: one validation convention, a `Validate()`
/// that throws Error naming the field.
///
/// An archive's `Visit(name, &field, constraints...)` takes a field of any supported type:
/// double, int, std::uint64_t, bool, std::string, an enum with EnumNames, a fixed-size
/// Eigen vector, Eigen::Quaterniond (x, y, z, w), std::vector of those, std::optional of any
/// of them, or a struct with its own Serialize (a nested map). `Group(name, fill)` nests
/// fields of this struct under a key of their own, for file layouts that group them.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "oat/common/error.h"

namespace oat {

/// The names of an enum's values, specialised beside the enum (Ceres' types.h):
///
///     template <>
///     struct EnumNames<MetricKind> {
///       static constexpr std::array<std::pair<MetricKind, std::string_view>, 2> kValues{
///           {{MetricKind::kTrace, "trace"}, {MetricKind::kMinEig, "min_eig"}}};
///     };
template <typename E>
struct EnumNames;

template <typename E>
concept NamedEnum = std::is_enum_v<E> && requires {
  EnumNames<E>::kValues;
};

template <NamedEnum E>
std::string_view EnumName(E value) {
  for (const auto& [v, name] : EnumNames<E>::kValues) {
    if (v == value) return name;
  }
  return "unknown";
}

/// "a, b or c": the accepted names, for error messages.
template <NamedEnum E>
std::string EnumChoices() {
  std::string out;
  const auto& values = EnumNames<E>::kValues;
  for (size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += i + 1 == values.size() ? " or " : ", ";
    out += values[i].second;
  }
  return out;
}

/// Parses a value's name; throws Error "field = 'text': expected a, b or c" otherwise.
template <NamedEnum E>
E ParseEnum(std::string_view text, std::string_view field) {
  for (const auto& [v, name] : EnumNames<E>::kValues) {
    if (name == text) return v;
  }
  std::string message(field);
  message += " = '";
  message += text;
  message += "': expected ";
  message += EnumChoices<E>();
  throw Error(message);
}

class FieldValidator;

/// "prefix.name", or "name" with an empty prefix.
inline std::string JoinFieldPath(const std::string& prefix, std::string_view name) {
  std::string path = prefix;
  if (!path.empty()) path += '.';
  path += name;
  return path;
}

/// Several scalar fields that a file writes as one list, such as a camera's intrinsics
/// [fx, fy, cx, cy]: `Packed<4> k{{&fx, &fy, &cx, &cy}}; a->Visit("intrinsics", &k);`.
template <int N>
struct Packed {
  std::array<double*, N> fields;
};

/// A struct with a field list.
template <typename T>
concept Serializable = requires(T& t, FieldValidator* a) {
  t.Serialize(a);
};

// ---------------------------------------------------------------------------------------
// Constraints on one field. Each returns an empty string when the value is acceptable and
// the reason it is not otherwise ("must be > 0"); a vector's constraints apply to every
// element.

struct Positive {
  std::string operator()(double v) const { return v > 0.0 ? "" : "must be > 0"; }
};
struct NonNegative {
  std::string operator()(double v) const { return v >= 0.0 ? "" : "must be >= 0"; }
};
/// lo ≤ v ≤ hi.
struct InRange {
  double lo, hi;
  std::string operator()(double v) const {
    if (v >= lo && v <= hi) return "";
    std::string message = "must be in [";
    message += ToString(lo);
    message += ", ";
    message += ToString(hi);
    return message + "]";
  }
};
/// v ≥ lo.
struct AtLeast {
  double lo;
  std::string operator()(double v) const {
    if (v >= lo) return "";
    return "must be >= " + ToString(lo);
  }
};
/// v < hi.
struct Below {
  double hi;
  std::string operator()(double v) const {
    if (v < hi) return "";
    return "must be < " + ToString(hi);
  }
};

// ---------------------------------------------------------------------------------------
// Tags: not constraints, but what a record's field is for (oat/common/column_archive.h).

/// The field is a column of the record's table (a study's summary.csv): a scalar's column is
/// `name` + `suffix`, a 3-vector's `name` + x, y, z + `suffix`, each value times `scale`
/// (for a table in other units than the file: radians in the file, degrees in the table); a
/// nested record's `name` prefixes its own columns. A field without it is not a column.
/// A column made WhenRecorded() is in a table only when some record of it sets the field: a
/// figure that only some studies have (a time offset's) leaves the others' tables as they
/// were.
struct Column {
  std::string name;
  std::string suffix;
  double scale = 1.0;
  bool when_recorded = false;
  explicit Column(std::string name_, std::string suffix_ = "", double scale_ = 1.0)
      : name(std::move(name_)), suffix(std::move(suffix_)), scale(scale_) {}
  Column WhenRecorded() && {
    when_recorded = true;
    return std::move(*this);
  }
};

/// The field is not in the record's file: a column the table computes from all records (a
/// run's normalised cost). The YAML reader and writer skip it.
struct NotInFile {};

template <typename C>
inline constexpr bool kIsTag = std::is_same_v<C, Column> || std::is_same_v<C, NotInFile>;

template <typename... C>
inline constexpr bool kNotInFile = (std::is_same_v<C, NotInFile> || ...);

// ---------------------------------------------------------------------------------------

/// Checks every field's constraints (and that every double is finite), naming the first
/// failing field with its path: "prefix.name[i] = value: reason". Nested structs are
/// checked through their own Validate() when they have one, else their fields.
class FieldValidator {
 public:
  explicit FieldValidator(std::string prefix) : prefix_(std::move(prefix)) {}

  template <typename T, typename... C>
  void Visit(std::string_view name, T* value, const C&... constraints) {
    Check(Path(name), *value, constraints...);
  }

  template <typename F>
  void Group(std::string_view name, F&& fill) {
    FieldValidator nested(Path(name));
    fill(&nested);
  }

 private:
  std::string Path(std::string_view name) const { return JoinFieldPath(prefix_, name); }

  template <typename... C>
  static void Check(const std::string& field, double value, const C&... constraints) {
    CheckFinite(field, value);
    (Apply(field, value, constraints), ...);
  }
  template <typename... C>
  static void Check(const std::string& field, int value, const C&... constraints) {
    (Apply(field, value, constraints), ...);
  }
  template <typename... C>
  static void Check(const std::string&, std::uint64_t, const C&...) {}
  template <typename... C>
  static void Check(const std::string&, bool, const C&...) {}
  template <typename... C>
  static void Check(const std::string&, const std::string&, const C&...) {}
  template <NamedEnum E, typename... C>
  static void Check(const std::string&, E, const C&...) {}
  template <int N, typename... C>
  static void Check(const std::string& field, const Eigen::Matrix<double, N, 1>& v,
                    const C&... constraints) {
    for (int i = 0; i < v.size(); ++i) {
      Check(field + "[" + std::to_string(i) + "]", v(i), constraints...);
    }
  }
  template <int N>
  static void Check(const std::string& field, const Packed<N>& packed) {
    for (int i = 0; i < N; ++i)
      CheckFinite(field + "[" + std::to_string(i) + "]", *packed.fields[i]);
  }
  static void Check(const std::string& field, const Eigen::Quaterniond& q) {  // (x, y, z, w)
    for (int i = 0; i < 4; ++i) {
      CheckFinite(field + "[" + std::to_string(i) + "] (" + "xyzw"[i] + ")", q.coeffs()(i));
    }
  }
  template <typename T, typename... C>
  static void Check(const std::string& field, const std::vector<T>& v, const C&... constraints) {
    for (size_t i = 0; i < v.size(); ++i) {
      Check(field + "[" + std::to_string(i) + "]", v[i], constraints...);
    }
  }
  template <typename T, typename... C>
  static void Check(const std::string& field, const std::optional<T>& v, const C&... constraints) {
    if (v) Check(field, *v, constraints...);
  }
  /// A field that reads and writes its own YAML (yaml_archive.h, OwnYaml) validates itself
  /// when it is read.
  template <typename T, typename... C>
  requires requires(const T& t) { t.WriteOwnYaml(); }
  static void Check(const std::string&, const T&, const C&...) {}
  template <Serializable T, typename... C>
  static void Check(const std::string& field, const T& nested, const C&...) {
    if constexpr (requires { nested.Validate(); }) {
      try {
        nested.Validate();
      } catch (const Error& e) {
        throw Error(field + "." + e.what());
      }
    } else {
      FieldValidator v(field);
      const_cast<T&>(nested).Serialize(&v);
    }
  }

  template <typename V, typename C>
  static void Apply(const std::string& field, V value, const C& constraint) {
    if constexpr (kIsTag<C>) return;
    const std::string reason = constraint(static_cast<double>(value));
    if (!reason.empty()) ThrowFieldError(field, value, reason);
  }

  std::string prefix_;
};

/// Checks the fields of `options` (FieldValidator); a struct's Validate() calls this first.
template <Serializable T>
void ValidateFields(const T& options, std::string prefix = "") {
  FieldValidator v(std::move(prefix));
  const_cast<T&>(options).Serialize(&v);
}

/// Lists the paths of every field ("metric.kind", "limits.v_max"); an optional field is
/// listed whether or not it is set, a nested struct as its own fields.
class FieldLister {
 public:
  explicit FieldLister(std::string prefix, std::vector<std::string>* out)
      : prefix_(std::move(prefix)), out_(out) {}

  template <typename T, typename... C>
  void Visit(std::string_view name, T* value, const C&...) {
    List(Path(name), value);
  }
  template <typename F>
  void Group(std::string_view name, F&& fill) {
    FieldLister nested(Path(name), out_);
    fill(&nested);
  }

 private:
  std::string Path(std::string_view name) const { return JoinFieldPath(prefix_, name); }
  template <typename T>
  void List(const std::string& path, T* value) {
    if constexpr (Serializable<T>) {
      FieldLister nested(path, out_);
      value->Serialize(&nested);
    } else if constexpr (requires {
                           typename T::value_type;
                           value->has_value();
                         }) {
      using Inner = typename T::value_type;
      if constexpr (Serializable<Inner>) {
        Inner inner = value->has_value() ? **value : Inner{};
        FieldLister nested(path, out_);
        inner.Serialize(&nested);
      } else {
        out_->push_back(path);
      }
    } else {
      out_->push_back(path);
    }
  }

  std::string prefix_;
  std::vector<std::string>* out_;
};

template <Serializable T>
std::vector<std::string> FieldNames(const T& options) {
  std::vector<std::string> names;
  FieldLister lister("", &names);
  const_cast<T&>(options).Serialize(&lister);
  return names;
}

}  // namespace oat

#include "oat/common/yaml.h"

#include <yaml-cpp/eventhandler.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/format.h"
#include "oat/common/limits.h"

namespace oat::yaml {
namespace {

std::string Scalar(const YAML::Node& node, std::string_view field, std::string_view expected) {
  if (!node.IsDefined() || node.IsNull()) {
    throw Error(std::string(field) + ": missing value (expected " + std::string(expected) + ")");
  }
  if (!node.IsScalar()) {
    throw Error(std::string(field) + ": expected " + std::string(expected) + ", got a " +
                (node.IsSequence() ? "sequence" : "map"));
  }
  return node.Scalar();
}

[[noreturn]] void BadValue(std::string_view field, const std::string& text,
                           std::string_view expected) {
  throw Error(std::string(field) + " = '" + text + "': expected " + std::string(expected));
}

}  // namespace

namespace {

/// "<source>: line L, column C: " for a message about the text at `mark`.
std::string Where(std::string_view source, const YAML::Mark& mark) {
  return std::string(source) + ": line " + std::to_string(mark.line + 1) + ", column " +
         std::to_string(mark.column + 1) + ": ";
}

/// A pass over the parser's events, before any node is built: refuses what would cost more
/// than the limits allow (docs/file_formats.md, "Limits") — a second document, a nesting
/// deeper than limits::kMaxYamlDepth, an alias to a node that is still open (a recursive
/// alias: the node would contain itself), and more than limits::kMaxYamlNodes nodes with
/// every alias expanded (a reader walks an alias as often as it is used: a kilobyte of nested
/// aliases can stand for a billion nodes). Its own memory is one count per anchor.
class LimitChecker : public YAML::EventHandler {
 public:
  explicit LimitChecker(std::string_view source) : source_(source) {}

  void OnDocumentStart(const YAML::Mark& mark) override { mark_ = mark; }
  void OnDocumentEnd() override {}
  void OnAnchor(const YAML::Mark& /*mark*/, const std::string& name) override {
    pending_name_ = name;
  }
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override { Leaf(mark, anchor); }
  void OnScalar(const YAML::Mark& mark, const std::string& /*tag*/, YAML::anchor_t anchor,
                const std::string& /*value*/) override {
    Leaf(mark, anchor);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    const auto it = anchors_.find(anchor);
    if (it == anchors_.end()) return;  // yaml-cpp refuses an unknown anchor itself
    if (it->second.open) {
      throw Error(Where(source_, mark) + "alias '*" + it->second.name +
                  "' refers to a node that contains it (a recursive alias): a node may only "
                  "repeat a node that is complete");
    }
    Add(mark, it->second.nodes);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& /*tag*/, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value /*style*/) override {
    Open(mark, anchor);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string& /*tag*/, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value /*style*/) override {
    Open(mark, anchor);
  }
  void OnMapEnd() override { Close(); }

  /// Where the document started.
  const YAML::Mark& document_mark() const { return mark_; }

 private:
  struct Anchor {
    std::string name;
    double nodes = 0.0;  ///< the anchored node's size, aliases within it expanded
    bool open = true;    ///< a sequence or map not yet ended
  };
  struct Container {
    YAML::anchor_t anchor;
    double nodes_before;  ///< the document's count when the container opened
  };

  void Anchored(YAML::anchor_t anchor, double nodes, bool open) {
    if (anchor == YAML::NullAnchor) return;
    anchors_[anchor] = {pending_name_, nodes, open};
  }
  void Leaf(const YAML::Mark& mark, YAML::anchor_t anchor) {
    Anchored(anchor, 1.0, false);
    Add(mark, 1.0);
  }
  void Open(const YAML::Mark& mark, YAML::anchor_t anchor) {
    if (open_.size() >= static_cast<size_t>(limits::kMaxYamlDepth)) {
      throw Error(Where(source_, mark) + "nested " + std::to_string(open_.size() + 1) +
                  " levels deep; the limit is " + std::to_string(limits::kMaxYamlDepth) +
                  " levels (docs/file_formats.md, \"Limits\")");
    }
    Anchored(anchor, 0.0, true);
    open_.push_back({anchor, nodes_});
    Add(mark, 1.0);
  }
  void Close() {
    const Container container = open_.back();
    open_.pop_back();
    if (container.anchor != YAML::NullAnchor) {
      Anchor& a = anchors_[container.anchor];
      a.nodes = nodes_ - container.nodes_before;
      a.open = false;
    }
  }
  void Add(const YAML::Mark& mark, double nodes) {
    nodes_ += nodes;
    if (nodes_ > limits::kMaxYamlNodes) {
      char count[32];
      std::snprintf(count, sizeof(count), "%.4g", limits::kMaxYamlNodes);
      throw Error(Where(source_, mark) + "more than " + count +
                  " nodes by here, every alias counted as the nodes it repeats (a reader walks "
                  "it that often); the limit is " +
                  count + " nodes, " +
                  limits::ApproximateBytes(limits::kMaxYamlNodes * limits::kYamlBytesPerNode) +
                  " loaded (docs/file_formats.md, \"Limits\")");
    }
  }

  std::string_view source_;
  YAML::Mark mark_;
  std::string pending_name_;
  std::map<YAML::anchor_t, Anchor> anchors_;
  std::vector<Container> open_;
  double nodes_ = 0.0;
};

/// Throws Error unless `text` is one YAML document within the limits of LimitChecker.
void CheckLimits(const std::string& text, std::string_view source) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  LimitChecker checker(source);
  if (!parser.HandleNextDocument(checker)) return;
  if (parser.HandleNextDocument(checker)) {
    throw Error(
        std::string(source) + ": line " + std::to_string(checker.document_mark().line + 1) +
        ": a second YAML document starts here: a file holds one document (the rest would be "
        "ignored)");
  }
}

}  // namespace

YAML::Node Parse(const std::string& text, std::string_view source) {
  try {
    CheckLimits(text, source);
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(Where(source, e.mark) + e.msg);
  }
}

YAML::Node ParseFile(const std::string& path, std::uintmax_t max_bytes) {
  return Parse(ReadFile(path, max_bytes), path);
}

void CheckKeys(const YAML::Node& node, std::string_view where,
               const std::vector<std::string_view>& allowed) {
  if (!node.IsMap()) {
    throw Error(std::string(where.empty() ? "document" : where) + ": expected a map of keys");
  }
  std::set<std::string> seen;
  for (const auto& entry : node) {
    if (!entry.first.IsScalar()) {
      throw Error(std::string(where.empty() ? "document" : where) +
                  ": map keys must be plain names");
    }
    const std::string key = entry.first.Scalar();
    if (!seen.insert(key).second) throw Error(Field(where, key) + ": duplicate key");
    bool known = false;
    for (const std::string_view a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (const std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw Error(Field(where, key) + ": unknown key (allowed: " + list + ")");
    }
  }
}

void CheckKeys(const YAML::Node& node, std::string_view where,
               std::initializer_list<std::string_view> allowed) {
  CheckKeys(node, where, std::vector<std::string_view>(allowed));
}

YAML::Node Require(const YAML::Node& node, std::string_view key, std::string_view where) {
  // operator[] on a scalar or a sequence throws yaml-cpp's own exception (found by the
  // config fuzzer: a methods: entry that is a scalar).
  if (node.IsDefined() && !node.IsNull() && !node.IsMap()) {
    throw Error(std::string(where.empty() ? "document" : where) +
                ": expected a map with the key '" + std::string(key) + "', got a " +
                (node.IsScalar() ? "scalar" : "sequence"));
  }
  const YAML::Node child = node[std::string(key)];
  if (!child.IsDefined()) throw Error(Field(where, key) + ": missing required key");
  return child;
}

std::string Field(std::string_view where, std::string_view key) {
  if (where.empty()) return std::string(key);
  if (where.back() == ':') return std::string(where) + " " + std::string(key);
  return std::string(where) + "." + std::string(key);
}

namespace {
// Parses all of `text` as a T (a leading '+' allowed for signed types).
template <typename T>
T ParseNumber(const std::string& text, std::string_view field, std::string_view expected) {
  T value{};
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (std::is_signed_v<T> && begin != end && *begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end) BadValue(field, text, expected);
  return value;
}
}  // namespace

double ReadDouble(const YAML::Node& node, std::string_view field) {
  const std::string text = Scalar(node, field, "a number");
  static const std::set<std::string> kNonFinite = {".nan", ".NaN",  ".NAN",  ".inf",  ".Inf",
                                                   ".INF", "+.inf", "-.inf", "-.Inf", "+.Inf",
                                                   "nan",  "inf",   "-inf"};
  if (kNonFinite.count(text) > 0) BadValue(field, text, "a finite number");
  const double value = ParseNumber<double>(text, field, "a number");
  if (!std::isfinite(value)) BadValue(field, text, "a finite number");
  return value;
}

int ReadInt(const YAML::Node& node, std::string_view field) {
  return ParseNumber<int>(Scalar(node, field, "an integer"), field, "an integer");
}

std::uint64_t ReadUint64(const YAML::Node& node, std::string_view field) {
  return ParseNumber<std::uint64_t>(Scalar(node, field, "a non-negative integer"), field,
                                    "a non-negative integer");
}

bool ReadBool(const YAML::Node& node, std::string_view field) {
  const std::string text = Scalar(node, field, "true or false");
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  BadValue(field, text, "true or false");
}

std::string ReadString(const YAML::Node& node, std::string_view field) {
  return Scalar(node, field, "a string");
}

Eigen::VectorXd ReadVector(const YAML::Node& node, std::string_view field, int size) {
  if (!node.IsDefined() || !node.IsSequence()) {
    throw Error(std::string(field) + ": expected a sequence of " + std::to_string(size) +
                " numbers");
  }
  if (static_cast<int>(node.size()) != size) {
    throw Error(std::string(field) + ": expected " + std::to_string(size) + " numbers, got " +
                std::to_string(node.size()));
  }
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) {
    v(i) = ReadDouble(node[i], std::string(field) + "[" + std::to_string(i) + "]");
  }
  return v;
}

std::string Emit(const YAML::Node& node) {
  YAML::Emitter out;
  out.SetDoublePrecision(std::numeric_limits<double>::max_digits10);
  out << node;
  return std::string(out.c_str()) + "\n";
}

YAML::Node Number(double value) {
  // YAML's own spellings of the non-finite numbers (a reader of the file gets a float).
  if (std::isnan(value)) return YAML::Node(".nan");
  if (std::isinf(value)) return YAML::Node(value > 0 ? ".inf" : "-.inf");
  return YAML::Node(FormatShortest(value));
}

YAML::Node VectorNode(const Eigen::VectorXd& v) {
  YAML::Node node(YAML::NodeType::Sequence);
  for (Eigen::Index i = 0; i < v.size(); ++i) node.push_back(Number(v(i)));
  node.SetStyle(YAML::EmitterStyle::Flow);
  return node;
}

}  // namespace oat::yaml

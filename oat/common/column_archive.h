#pragma once

/// A record's row in a table, from its field list (oat/common/archive.h): the fields tagged
/// `Column` are the table's columns, in the list's order, and nothing else is.
///
///     struct Run {
///       int trial = 0;
///       std::optional<double> cost;                 // absent: not recorded
///       std::optional<Eigen::Vector3d> sigma_q;     // [rad] in the file
///       template <typename Archive>
///       void Serialize(Archive* a) {
///         a->Visit("trial", &trial, Column("trial"));
///         a->Visit("cost", &cost, Column("cost"));
///         a->Visit("sigma_q", &sigma_q, Column("sigma_q", "_deg", kRadToDeg));
///       }
///     };
///     ColumnNames(Run{});   // trial, cost, sigma_qx_deg, sigma_qy_deg, sigma_qz_deg
///     ColumnCells(run);     // "3", "0.25", "1.5", ...
///
/// A cell is a number in its shortest exact form (times the column's scale), an integer, a
/// string, or 0/1 for a bool; it is empty for an unset optional and for a number that is
/// not finite. A nested record (or an unset optional one) gives its own columns, each
/// prefixed with its field's Column name. This is what keeps a study's summary.csv, its run
/// files and the readers of both (the report, the Python statistics) to one field list.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "oat/common/archive.h"
#include "oat/common/format.h"

namespace oat {

/// Collects the columns of a record: their names, or their cells.
class ColumnWriter {
 public:
  /// `when_recorded`, if given, receives each column's Column::when_recorded (a nested
  /// record's columns inherit their field's).
  ColumnWriter(std::vector<std::string>* names, std::vector<std::string>* cells,
               std::string prefix = "", std::vector<bool>* when_recorded = nullptr,
               bool inherited = false)
      : names_(names),
        cells_(cells),
        prefix_(std::move(prefix)),
        when_recorded_(when_recorded),
        inherited_(inherited) {}

  template <typename T, typename... C>
  void Visit(std::string_view, T* value, const C&... tags) {
    if constexpr (sizeof...(C) > 0) (Take(*value, tags), ...);
    (void)value;
  }
  template <typename F>
  void Group(std::string_view, F&& fill) {
    fill(this);
  }

 private:
  template <typename T, typename C>
  void Take(const T& value, const C& tag) {
    if constexpr (std::is_same_v<C, Column>) {
      current_ = inherited_ || tag.when_recorded;
      Write(value, tag);
    }
  }

  template <typename T>
  void Write(const std::optional<T>& value, const Column& column) {
    if (value) {
      Write(*value, column);
    } else if constexpr (Serializable<T>) {
      // An unset nested record: its columns, every cell empty.
      std::vector<std::string> names;
      std::vector<bool> flags;
      ColumnWriter counter(&names, nullptr, prefix_ + column.name, &flags, current_);
      T inner{};
      inner.Serialize(&counter);
      for (size_t i = 0; i < names.size(); ++i) {
        if (names_ != nullptr) names_->push_back(std::move(names[i]));
        if (cells_ != nullptr) cells_->emplace_back();
        if (when_recorded_ != nullptr) when_recorded_->push_back(flags[i]);
      }
    } else {
      WriteEmpty(T{}, column);
    }
  }
  template <Serializable T>
  void Write(const T& value, const Column& column) {
    ColumnWriter nested(names_, cells_, prefix_ + column.name, when_recorded_, current_);
    const_cast<T&>(value).Serialize(&nested);
  }
  void Write(double value, const Column& column) {
    Cell(column.name + column.suffix,
         std::isfinite(value) ? FormatShortest(column.scale * value) : std::string());
  }
  void Write(int value, const Column& column) {
    Cell(column.name + column.suffix, std::to_string(value));
  }
  void Write(std::uint64_t value, const Column& column) {
    Cell(column.name + column.suffix, std::to_string(value));
  }
  void Write(bool value, const Column& column) {
    Cell(column.name + column.suffix, value ? "1" : "0");
  }
  void Write(const std::string& value, const Column& column) {
    Cell(column.name + column.suffix, value);
  }
  template <NamedEnum E>
  void Write(E value, const Column& column) {
    Cell(column.name + column.suffix, std::string(EnumName(value)));
  }
  void Write(const Eigen::Vector3d& value, const Column& column) {
    static const char* const kAxes[] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      Cell(column.name + kAxes[i] + column.suffix,
           std::isfinite(value(i)) ? FormatShortest(column.scale * value(i)) : std::string());
    }
  }
  /// An unset optional scalar or vector: its columns, empty.
  template <typename T>
  void WriteEmpty(const T&, const Column& column) {
    if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      for (const char* axis : {"x", "y", "z"}) Cell(column.name + axis + column.suffix, "");
    } else {
      Cell(column.name + column.suffix, "");
    }
  }

  void Cell(const std::string& name, std::string cell) {
    if (names_ != nullptr) names_->push_back(prefix_ + name);
    if (cells_ != nullptr) cells_->push_back(std::move(cell));
    if (when_recorded_ != nullptr) when_recorded_->push_back(current_);
  }

  std::vector<std::string>* names_;
  std::vector<std::string>* cells_;
  std::string prefix_;
  std::vector<bool>* when_recorded_;
  bool inherited_;
  bool current_ = false;
};

/// The column names of a record type, in order.
template <Serializable T>
std::vector<std::string> ColumnNames(const T& record = T{}) {
  std::vector<std::string> names;
  ColumnWriter writer(&names, nullptr);
  const_cast<T&>(record).Serialize(&writer);
  return names;
}

/// Whether each of ColumnNames's columns is Column::WhenRecorded().
template <Serializable T>
std::vector<bool> ColumnsWhenRecorded() {
  std::vector<bool> flags;
  T record{};
  ColumnWriter writer(nullptr, nullptr, "", &flags);
  record.Serialize(&writer);
  return flags;
}

/// The cells of `record`'s row, in ColumnNames's order.
template <Serializable T>
std::vector<std::string> ColumnCells(const T& record) {
  std::vector<std::string> cells;
  ColumnWriter writer(nullptr, &cells);
  const_cast<T&>(record).Serialize(&writer);
  return cells;
}

}  // namespace oat

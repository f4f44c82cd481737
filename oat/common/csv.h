#pragma once

/// Strict reading of the CSV files OAT writes (docs/file_formats.md): a fixed header line,
/// then rows of exactly as many comma-separated fields. Every error names the source and
/// line, and for a bad field the column and the value as written:
///
///     imu.csv:7: column 'wx' = 'nan': must be finite
///
///     oat::CsvReader csv = oat::CsvReader::FromFile(path, "t,x,y");
///     while (csv.Next()) rows.push_back({csv.Double(0), csv.Double(1), csv.Double(2)});
///
/// Empty lines are skipped and a final '\r' is dropped (files edited on Windows); nothing
/// else is forgiven: a wrong header, a missing or extra field (as in a truncated last line),
/// a last line without its newline (a file cut inside its last number), a number that does
/// not parse in full, and NaN or infinity are errors.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace oat {

class CsvReader {
 public:
  /// Reads `text`, named `source` in errors (usually its path). Throws Error unless the
  /// first line is `header` exactly.
  CsvReader(std::string text, std::string source, std::string_view header);
  /// Reads the file at `path` (oat::ReadFile) of at most `max_bytes` (checked before it is
  /// read), named by its path in errors.
  static CsvReader FromFile(const std::string& path, std::string_view header,
                            std::uintmax_t max_bytes);

  // The fields of the current row point into the text this reader owns.
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  /// Splits the next non-empty line into fields; false at the end of the text. Throws
  /// Error unless the line has one field per header column.
  bool Next();

  /// Whether the field in `column` of the current row is empty (a value left out).
  bool Empty(std::size_t column) const { return fields_.at(column).empty(); }
  /// The field in `column` of the current row as a finite double, parsed in full.
  double Double(std::size_t column) const;
  /// The field as a non-negative integer, parsed in full.
  std::uint64_t Uint(std::size_t column) const;
  /// Three doubles from `column` on.
  Eigen::Vector3d Vector3(std::size_t column) const;
  /// The quaternion (x, y, z, w) in the four columns from `column` on, kept exactly as
  /// written (so a file round-trips bit for bit); throws unless its norm is 1 within 1e-6.
  Eigen::Quaterniond Quaternion(std::size_t column) const;

  /// The names of the header's columns.
  const std::vector<std::string>& columns() const { return columns_; }

  /// Throws Error("<source>:<line>: <message>") for the current line: for checks across
  /// fields or rows that the caller makes (times in order, a value in range).
  [[noreturn]] void Fail(std::string_view message) const;

 private:
  std::string_view NextLine();
  [[noreturn]] void FailField(std::size_t column, std::string_view requirement) const;

  std::string text_;
  std::string source_;
  std::string header_;
  std::vector<std::string> columns_;
  std::size_t pos_ = 0;
  long line_ = 0;
  std::vector<std::string_view> fields_;
};

}  // namespace oat

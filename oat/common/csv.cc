#include "oat/common/csv.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <system_error>
#include <utility>

#include "oat/common/error.h"
#include "oat/common/file_io.h"

namespace oat {
namespace {

// Longer lines are cut in messages: a header of hundreds of columns, or a data row where
// the header should be, would drown the message.
constexpr std::size_t kQuoteLimit = 80;

/// 'text' for a message, cut at kQuoteLimit; control bytes and a byte-order mark are shown
/// escaped (\x01, \uFEFF), so that two strings that differ in them never look the same.
std::string Quote(std::string_view text) {
  std::string out = "'";
  const std::string_view shown = text.substr(0, kQuoteLimit);
  for (std::size_t i = 0; i < shown.size(); ++i) {
    const auto c = static_cast<unsigned char>(shown[i]);
    if (shown.substr(i, 3) == "\xEF\xBB\xBF") {
      out.append("\\uFEFF");
      i += 2;
    } else if (c < 0x20 || c == 0x7f) {
      char escaped[8];
      std::snprintf(escaped, sizeof(escaped), "\\x%02X", c);
      out.append(escaped);
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  if (text.size() > kQuoteLimit) out.append("…");
  out.push_back('\'');
  return out;
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string_view::npos ? comma : comma - start));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

}  // namespace

CsvReader::CsvReader(std::string text, std::string source, std::string_view header)
    : text_(std::move(text)), source_(std::move(source)), header_(header) {
  // A UTF-8 byte-order mark (spreadsheet programs write one) is not part of the header.
  if (std::string_view(text_).substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
  for (const std::string_view name : SplitFields(header_)) columns_.emplace_back(name);
  const std::string_view first = NextLine();
  if (first != header_) {
    std::string message = "header ";
    message.append(Quote(first));
    message.append(": expected ");
    message.append(Quote(header_));
    if (header_.size() > kQuoteLimit) {
      message.append(" (");
      message.append(std::to_string(columns_.size()));
      message.append(" columns)");
    }
    Fail(message);
  }
}

CsvReader CsvReader::FromFile(const std::string& path, std::string_view header,
                              std::uintmax_t max_bytes) {
  return CsvReader(ReadFile(path, max_bytes), path, header);
}

bool CsvReader::Next() {
  while (pos_ < text_.size()) {
    const std::string_view line = NextLine();
    if (line.empty()) continue;
    fields_ = SplitFields(line);
    if (fields_.size() != columns_.size()) {
      std::string message = "has ";
      message.append(std::to_string(fields_.size()));
      message.append(" fields: expected ");
      message.append(std::to_string(columns_.size()));
      if (header_.size() <= kQuoteLimit) {
        message.append(" (");
        message.append(header_);
        message.push_back(')');
      }
      Fail(message);
    }
    return true;
  }
  return false;
}

double CsvReader::Double(std::size_t column) const {
  const std::string_view f = fields_.at(column);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), value);
  if (ec != std::errc() || ptr != f.data() + f.size()) FailField(column, "not a number");
  if (!std::isfinite(value)) FailField(column, "must be finite");
  return value;
}

std::uint64_t CsvReader::Uint(std::size_t column) const {
  const std::string_view f = fields_.at(column);
  std::uint64_t value = 0;
  const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), value);
  if (ec != std::errc() || ptr != f.data() + f.size()) {
    FailField(column, "not a non-negative integer");
  }
  return value;
}

Eigen::Vector3d CsvReader::Vector3(std::size_t column) const {
  return {Double(column), Double(column + 1), Double(column + 2)};
}

Eigen::Quaterniond CsvReader::Quaternion(std::size_t column) const {
  const Eigen::Quaterniond q(Double(column + 3), Double(column), Double(column + 1),
                             Double(column + 2));
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    std::string message = "quaternion '";
    message.append(columns_.at(column));
    message.append("…");
    message.append(columns_.at(column + 3));
    message.append("' has norm ");
    message.append(ToString(q.norm()));
    message.append(": must be a unit quaternion (within 1e-6)");
    Fail(message);
  }
  return q;
}

void CsvReader::Fail(std::string_view message) const {
  std::string text = source_;
  text.push_back(':');
  text.append(std::to_string(line_));
  text.append(": ");
  text.append(message);
  throw Error(text);
}

std::string_view CsvReader::NextLine() {
  const std::size_t end = text_.find('\n', pos_);
  std::string_view line(text_.data() + pos_,
                        (end == std::string::npos ? text_.size() : end) - pos_);
  pos_ = end == std::string::npos ? text_.size() : end + 1;
  ++line_;
  // A file cut inside its last number would read as a shorter number: every line OAT writes
  // ends with a newline, and a last line without one is refused.
  if (end == std::string::npos && !line.empty()) {
    Fail("the last line " + Quote(line) +
         " does not end with a newline: is the file cut short? (every line of a CSV file "
         "ends with one)");
  }
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

void CsvReader::FailField(std::size_t column, std::string_view requirement) const {
  std::string message = "column '";
  message.append(columns_.at(column));
  message.append("' = '");
  message.append(fields_.at(column));
  message.append("': ");
  message.append(requirement);
  Fail(message);
}

}  // namespace oat

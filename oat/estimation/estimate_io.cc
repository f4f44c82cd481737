#include "oat/estimation/estimate_io.h"

#include <charconv>
#include <cmath>
#include <string_view>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/format.h"

namespace oat::estimation {
namespace {

constexpr int kMeanColumns = 24;
constexpr int kSigmaColumns = kEstimateDim;
constexpr int kCovarianceColumns = kEstimateDim * (kEstimateDim + 1) / 2;  // 231
constexpr int kColumns = kMeanColumns + kSigmaColumns + kCovarianceColumns;

const char* const kTangentNames[kEstimateDim] = {
    "px",  "py",  "pz",  "thx", "thy",  "thz",  "vx",   "vy",    "vz",    "bgx",  "bgy",
    "bgz", "bax", "bay", "baz", "picx", "picy", "picz", "thicx", "thicy", "thicz"};

std::vector<std::string> HeaderNames() {
  std::vector<std::string> names = {"t",   "px",   "py",   "pz",   "qx",   "qy",   "qz",   "qw",
                                    "vx",  "vy",   "vz",   "bgx",  "bgy",  "bgz",  "bax",  "bay",
                                    "baz", "picx", "picy", "picz", "qicx", "qicy", "qicz", "qicw"};
  for (const char* n : kTangentNames) names.push_back(std::string("sigma_") + n);
  for (int i = 0; i < kEstimateDim; ++i) {
    for (int j = 0; j <= i; ++j)
      names.push_back("P_" + std::to_string(i) + "_" + std::to_string(j));
  }
  return names;
}

}  // namespace

std::string EstimatesCsvHeader() {
  std::string header;
  for (const std::string& n : HeaderNames()) {
    if (!header.empty()) header.push_back(',');
    header += n;
  }
  return header;
}

std::string EstimatesToCsv(const std::vector<EstimateSample>& estimates) {
  std::string out = EstimatesCsvHeader() + "\n";
  out.reserve(out.size() + estimates.size() * kColumns * 20);
  for (const EstimateSample& e : estimates) {
    AppendShortest(&out, e.t);
    const auto vec = [&out](const Eigen::Vector3d& v) {
      for (int i = 0; i < 3; ++i) {
        out.push_back(',');
        AppendShortest(&out, v[i]);
      }
    };
    const auto quat = [&out](const Eigen::Quaterniond& q) {
      for (int i = 0; i < 4; ++i) {
        out.push_back(',');
        AppendShortest(&out, q.coeffs()[i]);
      }
    };
    vec(e.p_WI);
    quat(e.q_WI);
    vec(e.v_W);
    vec(e.b_g);
    vec(e.b_a);
    vec(e.p_IC);
    quat(e.q_IC);
    for (int i = 0; i < kEstimateDim; ++i) {
      out.push_back(',');
      AppendShortest(&out, std::sqrt(std::max(e.covariance(i, i), 0.0)));
    }
    for (int i = 0; i < kEstimateDim; ++i) {
      for (int j = 0; j <= i; ++j) {
        out.push_back(',');
        AppendShortest(&out, e.covariance(i, j));
      }
    }
    out.push_back('\n');
  }
  return out;
}

std::vector<EstimateSample> ParseEstimatesCsv(const std::string& text, const std::string& source) {
  const std::vector<std::string> names = HeaderNames();
  const std::string header = EstimatesCsvHeader();
  std::vector<EstimateSample> out;
  std::size_t pos = 0;
  long line_number = 0;
  std::vector<std::string_view> fields;
  while (pos < text.size() || line_number == 0) {
    const std::size_t end = text.find('\n', pos);
    std::string_view line(text.data() + pos, (end == std::string::npos ? text.size() : end) - pos);
    pos = end == std::string::npos ? text.size() : end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const auto fail = [&](const std::string& message) -> void {
      throw Error(source + ":" + std::to_string(line_number) + ": " + message);
    };
    if (line_number == 1) {
      if (line != header) {
        fail("header is not the estimates header '" + header.substr(0, 60) + "…' (" +
             std::to_string(kColumns) + " columns)");
      }
      continue;
    }
    if (line.empty()) continue;
    fields.clear();
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      fields.push_back(line.substr(start, comma == std::string_view::npos ? comma : comma - start));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (static_cast<int>(fields.size()) != kColumns) {
      fail("has " + std::to_string(fields.size()) + " fields: expected " +
           std::to_string(kColumns));
    }
    const auto number = [&](int i) {
      double value = 0.0;
      const std::string_view f = fields[i];
      const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), value);
      if (ec != std::errc() || ptr != f.data() + f.size() || f.empty())
        fail("column '" + names[i] + "' = '" + std::string(f) + "': not a number");
      if (!std::isfinite(value))
        fail("column '" + names[i] + "' = '" + std::string(f) + "': must be finite");
      return value;
    };
    const auto vec = [&](int i) {
      return Eigen::Vector3d(number(i), number(i + 1), number(i + 2));
    };
    const auto quat = [&](int i) {
      const Eigen::Quaterniond q(number(i + 3), number(i), number(i + 1), number(i + 2));
      if (std::abs(q.norm() - 1.0) > 1e-6) {
        fail("quaternion '" + names[i] + "…" + names[i + 3] + "' has norm " + ToString(q.norm()) +
             ": must be a unit quaternion (within 1e-6)");
      }
      return q;
    };
    EstimateSample e;
    e.t = number(0);
    if (!out.empty() && !(e.t > out.back().t)) {
      fail("t = " + ToString(e.t) +
           ": must be greater than the previous row's t = " + ToString(out.back().t));
    }
    e.p_WI = vec(1);
    e.q_WI = quat(4);
    e.v_W = vec(8);
    e.b_g = vec(11);
    e.b_a = vec(14);
    e.p_IC = vec(17);
    e.q_IC = quat(20);
    int column = kMeanColumns + kSigmaColumns;
    for (int i = 0; i < kEstimateDim; ++i) {
      for (int j = 0; j <= i; ++j) {
        const double value = number(column++);
        e.covariance(i, j) = value;
        e.covariance(j, i) = value;
      }
    }
    for (int i = 0; i < kEstimateDim; ++i) {
      const double sigma = number(kMeanColumns + i);
      const double variance = e.covariance(i, i);
      if (variance < 0.0) {
        fail("column 'P_" + std::to_string(i) + "_" + std::to_string(i) +
             "' = " + ToString(variance) + ": a variance must be >= 0");
      }
      if (!(std::abs(sigma - std::sqrt(variance)) <= 1e-9 * std::max(sigma, 1e-300) + 1e-300)) {
        fail("column '" + names[kMeanColumns + i] + "' = " + ToString(sigma) +
             ": disagrees with its variance P_" + std::to_string(i) + "_" + std::to_string(i) +
             " = " + ToString(variance));
      }
    }
    out.push_back(e);
  }
  return out;
}

void WriteEstimates(const std::string& path, const std::vector<EstimateSample>& estimates) {
  WriteFileAtomically(path, EstimatesToCsv(estimates));
}

std::vector<EstimateSample> ReadEstimates(const std::string& path) {
  return ParseEstimatesCsv(ReadFile(path), path);
}

}  // namespace oat::estimation

#include "oat/estimation/estimate_io.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "oat/common/csv.h"
#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/format.h"
#include "oat/common/limits.h"

namespace oat::estimation {
namespace {

constexpr int kMeanColumns = 25;
constexpr int kSigmaColumns = kEstimateDim;
constexpr int kCovarianceColumns = kEstimateDim * (kEstimateDim + 1) / 2;  // 253
constexpr int kColumns = kMeanColumns + kSigmaColumns + kCovarianceColumns;

const char* const kTangentNames[kEstimateDim] = {
    "px",  "py",  "pz",  "thx", "thy",  "thz",  "vx",   "vy",    "vz",    "bgx",   "bgy",
    "bgz", "bax", "bay", "baz", "picx", "picy", "picz", "thicx", "thicy", "thicz", "td"};

std::vector<std::string> HeaderNames() {
  std::vector<std::string> names = {"t",    "px",   "py",   "pz",   "qx",   "qy",   "qz",
                                    "qw",   "vx",   "vy",   "vz",   "bgx",  "bgy",  "bgz",
                                    "bax",  "bay",  "baz",  "picx", "picy", "picz", "qicx",
                                    "qicy", "qicz", "qicw", "td"};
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
    out.push_back(',');
    AppendShortest(&out, e.t_d);
    // A covariance that is not known (NaN: the batch's rank-deficient case) is left out:
    // its σ and P cells are empty.
    const bool known = e.covariance.allFinite();
    for (int i = 0; i < kEstimateDim; ++i) {
      out.push_back(',');
      if (known) AppendShortest(&out, std::sqrt(std::max(e.covariance(i, i), 0.0)));
    }
    for (int i = 0; i < kEstimateDim; ++i) {
      for (int j = 0; j <= i; ++j) {
        out.push_back(',');
        if (known) AppendShortest(&out, e.covariance(i, j));
      }
    }
    out.push_back('\n');
  }
  return out;
}

std::vector<EstimateSample> ParseEstimatesCsv(const std::string& text, const std::string& source) {
  CsvReader csv(text, source, EstimatesCsvHeader());
  const std::vector<std::string>& names = csv.columns();
  std::vector<EstimateSample> out;
  while (csv.Next()) {
    EstimateSample e;
    e.t = csv.Double(0);
    if (!out.empty() && !(e.t > out.back().t)) {
      csv.Fail("t = " + ToString(e.t) +
               ": must be greater than the previous row's t = " + ToString(out.back().t));
    }
    e.p_WI = csv.Vector3(1);
    e.q_WI = csv.Quaternion(4);
    e.v_W = csv.Vector3(8);
    e.b_g = csv.Vector3(11);
    e.b_a = csv.Vector3(14);
    e.p_IC = csv.Vector3(17);
    e.q_IC = csv.Quaternion(20);
    e.t_d = csv.Double(24);
    if (csv.Empty(kMeanColumns)) {
      // No covariance (EstimatesToCsv's empty cells): every σ and P cell must be empty.
      for (int column = kMeanColumns; column < kColumns; ++column) {
        if (!csv.Empty(static_cast<size_t>(column))) {
          csv.Fail("column '" + names[static_cast<size_t>(column)] +
                   "' is set but sigma_px is empty: the covariance is all given or all left out");
        }
      }
      e.covariance.setConstant(std::numeric_limits<double>::quiet_NaN());
      out.push_back(e);
      continue;
    }
    int column = kMeanColumns + kSigmaColumns;
    for (int i = 0; i < kEstimateDim; ++i) {
      for (int j = 0; j <= i; ++j) {
        const double value = csv.Double(column++);
        e.covariance(i, j) = value;
        e.covariance(j, i) = value;
      }
    }
    for (int i = 0; i < kEstimateDim; ++i) {
      const double sigma = csv.Double(kMeanColumns + i);
      const double variance = e.covariance(i, i);
      if (variance < 0.0) {
        csv.Fail("column 'P_" + std::to_string(i) + "_" + std::to_string(i) +
                 "' = " + ToString(variance) + ": a variance must be >= 0");
      }
      if (!(std::abs(sigma - std::sqrt(variance)) <= 1e-9 * std::max(sigma, 1e-300) + 1e-300)) {
        csv.Fail("column '" + names[kMeanColumns + i] + "' = " + ToString(sigma) +
                 ": disagrees with its variance P_" + std::to_string(i) + "_" + std::to_string(i) +
                 " = " + ToString(variance));
      }
    }
    out.push_back(e);
  }
  return out;
}

std::vector<EstimateSample> ReadEstimates(const std::string& path) {
  std::vector<EstimateSample> estimates =
      ParseEstimatesCsv(ReadFile(path, limits::kMaxEstimatesFileBytes), path);
  if (estimates.empty()) {
    throw Error(path +
                ": no estimates (the header only): an estimates file has a row per estimate");
  }
  return estimates;
}

void WriteEstimates(const std::string& path, const std::vector<EstimateSample>& estimates) {
  WriteFileAtomically(path, EstimatesToCsv(estimates));
}

}  // namespace oat::estimation

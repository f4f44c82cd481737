#pragma once

/// Estimates on disk: one CSV row per EstimateSample (docs/estimation.md, "Output"):
///
///     t,px,py,pz,qx,qy,qz,qw,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz,
///     picx,picy,picz,qicx,qicy,qicz,qicw,
///     sigma_px … sigma_thicz          (21: √ of the covariance diagonal, tangent order
///                                      dp, dθ, dv, db_g, db_a, dp_IC, dθ_IC)
///     P_0_0,P_1_0,P_1_1,P_2_0, …      (231: the lower triangle, row by row)
///
/// A covariance that is not known (every entry NaN: the batch estimator's rank-deficient
/// case, batch_estimator.h) is written as empty σ and P cells, and read back as NaN.
///
/// Numbers in their shortest exact form (std::to_chars), so a file round-trips bit for bit.
/// Quaternions are stored (x, y, z, w), as everywhere in OAT (docs/architecture.md §3).

#include <string>
#include <vector>

#include "oat/estimation/estimate.h"

namespace oat::estimation {

/// The header row (without the newline).
std::string EstimatesCsvHeader();

std::string EstimatesToCsv(const std::vector<EstimateSample>& estimates);

/// Parses EstimatesToCsv's format. Errors name `source`:line: a wrong header, a wrong field
/// count, a number that does not parse or is not finite, a non-unit quaternion, times not
/// increasing, a negative variance, or a σ that disagrees with its variance.
std::vector<EstimateSample> ParseEstimatesCsv(const std::string& text, const std::string& source);

/// Writes atomically (oat/common/file_io.h).
void WriteEstimates(const std::string& path, const std::vector<EstimateSample>& estimates);
/// Reads a file written by WriteEstimates (Error naming the path if it cannot be read, or
/// if it holds no estimate: a header-only file).
std::vector<EstimateSample> ReadEstimates(const std::string& path);

}  // namespace oat::estimation

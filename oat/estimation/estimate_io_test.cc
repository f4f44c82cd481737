#include "oat/estimation/estimate_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <limits>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/estimation/estimate.h"

namespace oat::estimation {
namespace {

std::vector<EstimateSample> RandomEstimates(int n) {
  Random rng(23);
  std::vector<EstimateSample> out;
  for (int i = 0; i < n; ++i) {
    EstimateSample e;
    e.t = 0.1 * i + 1.0 / 3.0;  // not exactly representable in decimal
    e.p_WI = rng.Gaussian<3>();
    e.q_WI = QuaternionExp<double>(Eigen::Vector3d(rng.Gaussian<3>()));
    e.v_W = rng.Gaussian<3>();
    e.b_g = 1e-3 * rng.Gaussian<3>();
    e.b_a = 1e-2 * rng.Gaussian<3>();
    e.p_IC = rng.Gaussian<3>();
    e.q_IC = QuaternionExp<double>(Eigen::Vector3d(rng.Gaussian<3>()));
    e.t_d = 1e-3 * rng.Gaussian();
    // Symmetric, diagonally dominant, with values of every kind of decimal length.
    for (int r = 0; r < kEstimateDim; ++r) {
      for (int c = 0; c <= r; ++c) {
        e.covariance(r, c) = e.covariance(c, r) = 1e-6 * rng.Gaussian();
      }
      e.covariance(r, r) = 1e-4 * (1.0 + rng.Uniform01());
    }
    e.covariance(3, 3) = 1e-300;  // extremes survive too
    out.push_back(e);
  }
  return out;
}

std::string ParseErrorOf(const std::string& text) {
  try {
    ParseEstimatesCsv(text, "est.csv");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(EstimateIoTest, RoundTripIsBitExact) {
  const std::vector<EstimateSample> a = RandomEstimates(7);
  const std::string path =
      (std::filesystem::temp_directory_path() / "oat_estimation_test_estimates.csv").string();
  WriteEstimates(path, a);
  const std::vector<EstimateSample> b = ReadEstimates(path);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t);
    EXPECT_EQ(a[i].p_WI, b[i].p_WI);
    EXPECT_EQ(a[i].q_WI.coeffs(), b[i].q_WI.coeffs());
    EXPECT_EQ(a[i].v_W, b[i].v_W);
    EXPECT_EQ(a[i].b_g, b[i].b_g);
    EXPECT_EQ(a[i].b_a, b[i].b_a);
    EXPECT_EQ(a[i].p_IC, b[i].p_IC);
    EXPECT_EQ(a[i].q_IC.coeffs(), b[i].q_IC.coeffs());
    EXPECT_EQ(a[i].t_d, b[i].t_d);
    EXPECT_EQ(a[i].covariance, b[i].covariance);
  }
  EXPECT_EQ(EstimatesToCsv(b), ReadFile(path));  // and writes the same bytes again
  std::filesystem::remove(path);
}

TEST(EstimateIoTest, HeaderNamesMeanTangentSigmasAndTheLowerTriangle) {
  const std::string header = EstimatesCsvHeader();
  EXPECT_EQ(std::count(header.begin(), header.end(), ',') + 1, 25 + 22 + 253);
  EXPECT_EQ(header.substr(0, 99),
            "t,px,py,pz,qx,qy,qz,qw,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz,picx,picy,picz,qicx,qicy,qicz,"
            "qicw,td,sigma");
  EXPECT_NE(header.find(",qicw,td,sigma_px,sigma_py,"), std::string::npos);
  EXPECT_NE(header.find(",sigma_thicz,sigma_td,P_0_0,P_1_0,P_1_1,P_2_0,"), std::string::npos);
  EXPECT_EQ(header.substr(header.size() - 15), "P_21_20,P_21_21");
}

TEST(EstimateIoTest, BadFilesGiveFileAndLineErrors) {
  const std::string good = EstimatesToCsv(RandomEstimates(3));
  const std::string header = good.substr(0, good.find('\n') + 1);
  const std::string row2 =
      good.substr(header.size(), good.find('\n', header.size()) + 1 - header.size());
  EXPECT_NE(ParseErrorOf("t,px\n").find("est.csv:1: header"), std::string::npos);
  EXPECT_NE(ParseErrorOf("").find("est.csv:1: header"), std::string::npos);
  // Line 3: a field missing.
  std::string bad = header + row2 + row2.substr(0, row2.rfind(',')) + "\n";
  EXPECT_NE(ParseErrorOf(bad).find("est.csv:3: has 299 fields: expected 300"), std::string::npos)
      << ParseErrorOf(bad);
  // Line 2: not a number / not finite.
  std::string nan_row = row2;
  nan_row.replace(nan_row.find(','), 1, ",nan,");
  nan_row.erase(nan_row.find(",nan,") + 5,
                nan_row.find(',', nan_row.find(",nan,") + 5) - (nan_row.find(",nan,") + 5) + 1);
  EXPECT_NE(ParseErrorOf(header + nan_row).find("est.csv:2: column 'px' = 'nan': must be finite"),
            std::string::npos)
      << ParseErrorOf(header + nan_row);
  std::string word_row = row2;
  word_row.replace(0, word_row.find(','), "soon");
  EXPECT_NE(ParseErrorOf(header + word_row).find("est.csv:2: column 't' = 'soon': not a number"),
            std::string::npos);
  // Line 3: time not increasing.
  EXPECT_NE(ParseErrorOf(header + row2 + row2).find("est.csv:3: t = "), std::string::npos);
  // A non-unit quaternion.
  std::vector<EstimateSample> e = RandomEstimates(1);
  e[0].q_IC.coeffs() *= 1.01;
  EXPECT_NE(ParseErrorOf(EstimatesToCsv(e)).find("est.csv:2: quaternion 'qicx…qicw' has norm"),
            std::string::npos)
      << ParseErrorOf(EstimatesToCsv(e));
  // A σ that does not match its variance.
  const std::string wrong_sigma = EstimatesToCsv(RandomEstimates(1));
  std::vector<std::string> fields;
  std::string line = wrong_sigma.substr(header.size());
  line.pop_back();
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  fields[25] = "1";  // sigma_px
  std::string rebuilt = header;
  for (std::size_t i = 0; i < fields.size(); ++i) rebuilt += (i ? "," : "") + fields[i];
  EXPECT_NE(ParseErrorOf(rebuilt + "\n").find("est.csv:2: column 'sigma_px' = 1: disagrees"),
            std::string::npos)
      << ParseErrorOf(rebuilt + "\n");
  EXPECT_THROW(ReadEstimates("/nonexistent/estimates.csv"), Error);
}

// Issue 28: a header-only file is an error naming it (oat evaluate printed RMS 0, NEES 0),
// and a covariance that is not known (the batch's rank-deficient case) round-trips as empty
// cells.
TEST(EstimateIoTest, AHeaderOnlyFileIsAnErrorNamingIt) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "oat_estimation_test_empty.csv").string();
  WriteEstimates(path, {});
  try {
    ReadEstimates(path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": no estimates (the header only)"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove(path);
}

TEST(EstimateIoTest, AnUnknownCovarianceIsWrittenAsEmptyCellsAndReadBackAsNan) {
  std::vector<EstimateSample> a = RandomEstimates(3);
  a[1].covariance.setConstant(std::numeric_limits<double>::quiet_NaN());
  const std::string text = EstimatesToCsv(a);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  const std::vector<EstimateSample> b = ParseEstimatesCsv(text, "est.csv");
  ASSERT_EQ(b.size(), 3u);
  EXPECT_TRUE(b[1].covariance.array().isNaN().all());
  EXPECT_EQ(b[1].p_WI, a[1].p_WI);
  EXPECT_EQ(b[2].covariance, a[2].covariance);
  EXPECT_EQ(EstimatesToCsv(b), text);
  // Half a covariance is not a missing one.
  std::string half = text;
  const size_t row = half.find('\n', half.find('\n') + 1) + 1;  // the second estimate
  size_t at = row;
  for (int commas = 0; commas < 25 + 22; ++at) commas += half[at] == ',';
  half.insert(at, "1");  // P_0_0 of the unknown row
  EXPECT_NE(ParseErrorOf(half).find("column 'P_0_0' is set but sigma_px is empty"),
            std::string::npos)
      << ParseErrorOf(half);
}

TEST(CalibratedRigTest, IsTheLastEstimateWithItsSigmaAndReadsBackAsARig) {
  // A random SPD covariance; the rig keeps everything but T_IC and the prior, which become
  // the estimate and its largest σ per axis; the file reads back (sensor::ReadRigFile's
  // layout) to the same rig, and its metadata holds σ = sqrt(diag P) and P itself.
  Random rng(5);
  EstimateCovariance A;
  for (int i = 0; i < kEstimateDim; ++i) A.col(i) = rng.Gaussian<kEstimateDim>();
  EstimateSample e;
  e.t = 5.5;
  e.p_IC = Eigen::Vector3d(0.1, -0.02, 0.003);
  e.q_IC = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5) * QuaternionExp(Eigen::Vector3d(0.01, 0, 0));
  e.covariance = 1e-6 * A * A.transpose();
  sensor::Calibration rig;
  rig.camera_rate = 30;
  const CalibratedRig c = Calibrate(rig, e);
  EXPECT_EQ(c.rig.camera_rate, 30);
  EXPECT_EQ(c.rig.T_IC_initial.p, e.p_IC);
  EXPECT_EQ(c.rig.T_IC_true.p, e.p_IC);
  EXPECT_NEAR(c.rig.T_IC_initial.q.angularDistance(e.q_IC), 0.0, 1e-15);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(c.sigma_p_IC[i], std::sqrt(e.covariance(15 + i, 15 + i)));
    EXPECT_DOUBLE_EQ(c.sigma_q_IC[i], std::sqrt(e.covariance(18 + i, 18 + i)));
  }
  EXPECT_EQ(c.rig.prior_std_p_IC, c.sigma_p_IC.maxCoeff());
  EXPECT_EQ(c.rig.prior_std_q_IC, c.sigma_q_IC.maxCoeff());
  EXPECT_EQ(c.covariance, (e.covariance.block<6, 6>(15, 15)));
  // The time offset was calibrated (its variance > 0): the rig's t_d and its σ are the
  // estimate's, and read back.
  e.t_d = 0.0042;
  const CalibratedRig with_t_d = Calibrate(rig, e);
  ASSERT_TRUE(with_t_d.sigma_t_d.has_value());
  EXPECT_DOUBLE_EQ(*with_t_d.sigma_t_d, std::sqrt(e.covariance(21, 21)));
  EXPECT_EQ(with_t_d.rig.timeshift_cam_imu, 0.0042);
  EXPECT_EQ(with_t_d.rig.timeshift_prior_std, with_t_d.sigma_t_d);
  YAML::Node td_metadata;
  const sensor::Calibration td_back = sensor::ParseCalibrationYaml(
      CalibratedRigText(with_t_d, YAML::Node()), "calibrated.yaml", &td_metadata);
  EXPECT_EQ(td_back.TimeOffset(), 0.0042);
  EXPECT_EQ(td_metadata["sigma_t_d"].as<double>(), *with_t_d.sigma_t_d);
  // Held (variance 0): the rig keeps its own offset.
  EstimateSample held = e;
  held.covariance.row(21).setZero();
  held.covariance.col(21).setZero();
  rig.timeshift_cam_imu = 0.001;
  const CalibratedRig kept = Calibrate(rig, held);
  EXPECT_FALSE(kept.sigma_t_d.has_value());
  EXPECT_EQ(kept.rig.timeshift_cam_imu, 0.001);
  rig.timeshift_cam_imu.reset();
  YAML::Node origin;
  origin["dataset"] = "run7";
  YAML::Node metadata;
  const sensor::Calibration back =
      sensor::ParseCalibrationYaml(CalibratedRigText(c, origin), "calibrated.yaml", &metadata);
  EXPECT_EQ(back.T_IC_initial.p, c.rig.T_IC_initial.p);
  EXPECT_EQ(back.T_IC_initial.q.coeffs(), c.rig.T_IC_initial.q.coeffs());
  EXPECT_EQ(back.prior_std_q_IC, c.rig.prior_std_q_IC);
  EXPECT_EQ(metadata["dataset"].Scalar(), "run7");
  EXPECT_EQ(metadata["sigma_p_IC"][1].as<double>(), c.sigma_p_IC[1]);
  EXPECT_EQ(metadata["covariance_T_IC"][2][4].as<double>(), c.covariance(2, 4));
  // Nothing calibrated is refused: T_IC held fixed, or its σ still the prior's.
  EstimateSample uninformed = e;
  uninformed.covariance.block<6, 6>(15, 15).setZero();
  EXPECT_THROW(Calibrate(rig, uninformed), Error);
  uninformed.covariance.block<3, 3>(15, 15).diagonal().setConstant(std::pow(rig.prior_std_p_IC, 2));
  uninformed.covariance.block<3, 3>(18, 18).diagonal().setConstant(std::pow(rig.prior_std_q_IC, 2));
  EXPECT_THROW(Calibrate(rig, uninformed), Error);
  e.covariance(16, 16) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Calibrate(rig, e), Error);
}

}  // namespace
}  // namespace oat::estimation

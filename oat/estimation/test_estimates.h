#pragma once

// Test helper: two estimators' runs equal to the bit (not installed).

#include <gtest/gtest.h>

#include <cstddef>
#include <vector>

#include "oat/estimation/estimate.h"

namespace oat::estimation::testing {

/// Every bit of two runs' estimates equal (t_d aside when `except_time_offset`: a known
/// offset reported against frames re-stamped by hand).
inline void ExpectBitIdentical(const std::vector<EstimateSample>& a,
                               const std::vector<EstimateSample>& b,
                               bool except_time_offset = false) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t) << i;
    EXPECT_EQ(a[i].p_WI, b[i].p_WI) << i;
    EXPECT_EQ(a[i].q_WI.coeffs(), b[i].q_WI.coeffs()) << i;
    EXPECT_EQ(a[i].v_W, b[i].v_W) << i;
    EXPECT_EQ(a[i].b_g, b[i].b_g) << i;
    EXPECT_EQ(a[i].b_a, b[i].b_a) << i;
    EXPECT_EQ(a[i].p_IC, b[i].p_IC) << i;
    EXPECT_EQ(a[i].q_IC.coeffs(), b[i].q_IC.coeffs()) << i;
    if (!except_time_offset) {
      EXPECT_EQ(a[i].t_d, b[i].t_d) << i;
    }
    EXPECT_EQ(a[i].covariance, b[i].covariance) << i;
  }
}

}  // namespace oat::estimation::testing

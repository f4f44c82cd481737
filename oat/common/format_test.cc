#include "oat/common/format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "oat/common/error.h"

namespace oat {
namespace {

TEST(FormatTest, WritesTheShortestFormsAndRows) {
  EXPECT_EQ(FormatShortest(0.1), "0.1");
  EXPECT_EQ(FormatShortest(2.0), "2");
  EXPECT_EQ(FormatShortest(-0.0), "-0");
  EXPECT_EQ(FormatShortest(1e-17), "1e-17");
  EXPECT_EQ(FormatShortest(std::nan("")), "nan");
  EXPECT_EQ(FormatShortest(-HUGE_VAL), "-inf");
  std::string row = "x ";
  AppendShortestRow(&row, {0.25, 3.0}, ' ');
  EXPECT_EQ(row, "x 0.25 3\n");
}

TEST(FormatTest, ErrorMessagesSpellDoublesTheSameWay) {
  for (const double v : {0.1, 1.0 / 3.0, -0.0, 6.02214076e23, 5e-324}) {
    EXPECT_EQ(ToString(v), FormatShortest(v));
  }
}

}  // namespace
}  // namespace oat

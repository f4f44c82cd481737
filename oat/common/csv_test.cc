#include "oat/common/csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "oat/common/file_io.h"
#include "oat/common/format.h"
#include "oat/common/test_errors.h"

namespace oat {
namespace {

using testing::ErrorOf;
using ::testing::HasSubstr;

constexpr const char* kHeader = "t,n,qx,qy,qz,qw";

/// Reads every row of `text` as (t, n, quaternion), as a dataset reader would.
void ReadAll(const std::string& text) {
  CsvReader csv(text, "in.csv", kHeader);
  while (csv.Next()) {
    csv.Double(0);
    csv.Uint(1);
    csv.Quaternion(2);
  }
}

TEST(CsvReaderTest, ReadsRowsAndSkipsEmptyLinesAndCarriageReturns) {
  CsvReader csv("t,n,qx,qy,qz,qw\r\n0.5,3,0,0,0,1\r\n\n-1e-17,18446744073709551615,0,0.6,0,0.8\n",
                "in.csv", kHeader);
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(csv.Double(0), 0.5);
  EXPECT_EQ(csv.Uint(1), 3u);
  EXPECT_EQ(csv.Quaternion(2).coeffs(), Eigen::Vector4d(0, 0, 0, 1));
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(csv.Double(0), -1e-17);
  EXPECT_EQ(csv.Uint(1), 18446744073709551615u);
  EXPECT_EQ(csv.Vector3(3), Eigen::Vector3d(0.6, 0, 0.8));
  EXPECT_FALSE(csv.Next());
  EXPECT_EQ(csv.columns(), (std::vector<std::string>{"t", "n", "qx", "qy", "qz", "qw"}));
}

TEST(CsvReaderTest, ShortestFormsReadBackBitForBit) {
  // The writer's side of the round trip (oat/common/format.h).
  const double values[] = {0.1, 1.0 / 3.0, -0.0, 5e-324, 1.7976931348623157e308, 9.81};
  std::string text = "t\n";
  for (const double v : values) AppendShortestRow(&text, {v});
  CsvReader csv(text, "in.csv", "t");
  for (const double v : values) {
    ASSERT_TRUE(csv.Next());
    EXPECT_EQ(FormatShortest(csv.Double(0)), FormatShortest(v));
    EXPECT_EQ(std::signbit(csv.Double(0)), std::signbit(v));
  }
  EXPECT_FALSE(csv.Next());
}

TEST(CsvReaderTest, AWrongHeaderNamesWhatWasFoundAndWhatWasExpected) {
  EXPECT_EQ(ErrorOf([] { ReadAll("t,m,qx,qy,qz,qw\n"); }),
            "in.csv:1: header 't,m,qx,qy,qz,qw': expected 't,n,qx,qy,qz,qw'");
  EXPECT_EQ(ErrorOf([] { ReadAll(""); }), "in.csv:1: header '': expected 't,n,qx,qy,qz,qw'");
  // A long header (or a data row where the header should be) is cut, with the column count.
  std::string header;
  for (int i = 0; i < 100; ++i) {
    header += i ? ",c" : "c";
    header += std::to_string(i);
  }
  const std::string error = ErrorOf([&] { CsvReader("c0\n", "long.csv", header); });
  EXPECT_THAT(error, HasSubstr("long.csv:1: header 'c0': expected 'c0,c1,c2,"));
  EXPECT_THAT(error, HasSubstr("…' (100 columns)"));
  EXPECT_LT(error.size(), 160u);
}

TEST(CsvReaderTest, MissingAndExtraFieldsAreErrorsNamingTheLine) {
  EXPECT_EQ(ErrorOf([] { ReadAll("t,n,qx,qy,qz,qw\n0,1,0,0,0,1\n0,1,0,0,0\n"); }),
            "in.csv:3: has 5 fields: expected 6 (t,n,qx,qy,qz,qw)");
  EXPECT_EQ(ErrorOf([] { ReadAll("t,n,qx,qy,qz,qw\n0,1,0,0,0,1,\n"); }),
            "in.csv:2: has 7 fields: expected 6 (t,n,qx,qy,qz,qw)");
  // A file cut off in its last line, without the final newline.
  EXPECT_EQ(ErrorOf([] { ReadAll("t,n,qx,qy,qz,qw\n0,1,0,0,0,1\n1,1,0,0"); }),
            "in.csv:3: the last line '1,1,0,0' does not end with a newline: is the file cut "
            "short? (every line of a CSV file ends with one)");
  // Empty lines count for the line number.
  EXPECT_THAT(ErrorOf([] { ReadAll("t,n,qx,qy,qz,qw\n\n\n0,1\n"); }), HasSubstr("in.csv:4: "));
}

TEST(CsvReaderTest, AFileCutInsideItsLastNumberIsRefusedNotReadAsAShorterNumber) {
  // "0.125" cut to "0.12" would parse in full; the missing newline gives it away.
  const std::string whole = "t,n,qx,qy,qz,qw\n0,1,0,0,0,1\n0.125,2,0,0,0,1\n";
  ReadAll(whole);
  EXPECT_EQ(ErrorOf([&] { ReadAll(whole.substr(0, whole.size() - 12)); }),
            "in.csv:3: the last line '0.12' does not end with a newline: is the file cut short? "
            "(every line of a CSV file ends with one)");
  EXPECT_THAT(ErrorOf([] { ReadAll("t,n,qx,qy,qz,qw"); }),
              HasSubstr("in.csv:1: the last line 't,n,qx,qy,qz,qw' does not end with a newline"));
  ReadAll("t,n,qx,qy,qz,qw\r\n0,1,0,0,0,1\r\n");  // a Windows line end is one too
}

TEST(CsvReaderTest, BadNumbersNameTheColumnAndTheValueAsWritten) {
  const auto row = [](const std::string& fields) {
    return ErrorOf([&] { ReadAll(std::string(kHeader) + "\n" + fields + "\n"); });
  };
  EXPECT_EQ(row("nan,1,0,0,0,1"), "in.csv:2: column 't' = 'nan': must be finite");
  EXPECT_EQ(row("-inf,1,0,0,0,1"), "in.csv:2: column 't' = '-inf': must be finite");
  EXPECT_EQ(row("1e999,1,0,0,0,1"), "in.csv:2: column 't' = '1e999': not a number");
  EXPECT_EQ(row("0.5s,1,0,0,0,1"), "in.csv:2: column 't' = '0.5s': not a number");
  EXPECT_EQ(row(" 0.5,1,0,0,0,1"), "in.csv:2: column 't' = ' 0.5': not a number");
  EXPECT_EQ(row(",1,0,0,0,1"), "in.csv:2: column 't' = '': not a number");
  EXPECT_EQ(row("0,-1,0,0,0,1"), "in.csv:2: column 'n' = '-1': not a non-negative integer");
  EXPECT_EQ(row("0,1.0,0,0,0,1"), "in.csv:2: column 'n' = '1.0': not a non-negative integer");
  EXPECT_EQ(row("0,1,0,0,0,x"), "in.csv:2: column 'qw' = 'x': not a number");
}

TEST(CsvReaderTest, ANonUnitQuaternionIsAnErrorNamingItsColumns) {
  EXPECT_EQ(ErrorOf([] { ReadAll("t,n,qx,qy,qz,qw\n0,1,0,0,0,1.01\n"); }),
            "in.csv:2: quaternion 'qx…qw' has norm 1.01: must be a unit quaternion (within 1e-6)");
  // Within 1e-6 it is kept exactly as written, not normalised.
  CsvReader csv("q0,q1,q2,q3\n0,0,0,1.0000005\n", "in.csv", "q0,q1,q2,q3");
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(csv.Quaternion(0).w(), 1.0000005);
}

TEST(CsvReaderTest, FailNamesTheCurrentLine) {
  CsvReader csv("t\n1\n\n2\n", "in.csv", "t");
  ASSERT_TRUE(csv.Next());
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(ErrorOf([&] { csv.Fail("t = 2: out of order"); }), "in.csv:4: t = 2: out of order");
}

TEST(CsvReaderTest, FromFileNamesThePath) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "oat_csv_reader_test.csv").string();
  WriteFileAtomically(path, "t\n1\nx\n");
  CsvReader csv = CsvReader::FromFile(path, "t", 1000);
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(csv.Double(0), 1.0);
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(ErrorOf([&] { csv.Double(0); }), path + ":3: column 't' = 'x': not a number");
  // A file larger than its cap is refused before it is read.
  EXPECT_THAT(ErrorOf([&] { CsvReader::FromFile(path, "t", 5); }), HasSubstr("6 bytes"));
  std::filesystem::remove(path);
  EXPECT_THAT(ErrorOf([&] { CsvReader::FromFile(path, "t", 1000); }), HasSubstr(path));
}

}  // namespace
}  // namespace oat

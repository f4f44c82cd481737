#include "oat/common/yaml.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "oat/common/error.h"
#include "oat/common/test_errors.h"

namespace oat::yaml {
namespace {

using ::testing::HasSubstr;

using oat::testing::ErrorOf;

TEST(YamlTest, ReadsTypedScalars) {
  const YAML::Node root = Parse("a: 1.5\nb: -3\nc: true\nd: hello\ne: [1, 2e-3, +4]\nf: 7", "t");
  EXPECT_DOUBLE_EQ(ReadDouble(root["a"], "a"), 1.5);
  EXPECT_EQ(ReadInt(root["b"], "b"), -3);
  EXPECT_TRUE(ReadBool(root["c"], "c"));
  EXPECT_EQ(ReadString(root["d"], "d"), "hello");
  EXPECT_EQ(ReadVector(root["e"], "e", 3), Eigen::Vector3d(1, 2e-3, 4));
  EXPECT_EQ(ReadUint64(root["f"], "f"), 7u);
}

TEST(YamlTest, ErrorsNameTheFieldAndTheValue) {
  const YAML::Node root = Parse("a: abc\nb: 2.5\nc: .nan\nd: [1, x]\ne: [1]\nf: -1", "t");
  EXPECT_THAT(ErrorOf([&] { ReadDouble(root["a"], "cfg.a"); }), HasSubstr("cfg.a = 'abc'"));
  EXPECT_THAT(ErrorOf([&] { ReadInt(root["b"], "cfg.b"); }), HasSubstr("cfg.b = '2.5'"));
  EXPECT_THAT(ErrorOf([&] { ReadDouble(root["c"], "cfg.c"); }), HasSubstr("finite"));
  EXPECT_THAT(ErrorOf([&] { ReadVector(root["d"], "cfg.d", 2); }), HasSubstr("cfg.d[1] = 'x'"));
  EXPECT_THAT(ErrorOf([&] { ReadVector(root["e"], "cfg.e", 2); }), HasSubstr("expected 2"));
  EXPECT_THAT(ErrorOf([&] { ReadUint64(root["f"], "cfg.f"); }), HasSubstr("cfg.f = '-1'"));
  EXPECT_THAT(ErrorOf([&] { ReadDouble(root["missing"], "cfg.g"); }), HasSubstr("cfg.g"));
}

TEST(YamlTest, UnknownAndMissingKeysAreErrors) {
  const YAML::Node root = Parse("order: 5\nspeling: 1", "t");
  EXPECT_THAT(ErrorOf([&] {
                CheckKeys(root, "traj.yaml", {"order", "spelling"});
              }),
              HasSubstr("traj.yaml.speling: unknown key"));
  EXPECT_THAT(ErrorOf([&] { Require(root, "t0", "traj.yaml:"); }),
              HasSubstr("traj.yaml: t0: missing required key"));
  const YAML::Node duplicate = Parse("order: 5\norder: 4", "t");
  EXPECT_THAT(ErrorOf([&] { CheckKeys(duplicate, "cfg", {"order"}); }),
              HasSubstr("cfg.order: duplicate key"));
  const YAML::Node complex_key = Parse("? [a, b]\n: 1", "t");
  EXPECT_THAT(ErrorOf([&] { CheckKeys(complex_key, "cfg", {"order"}); }), HasSubstr("plain names"));
}

TEST(YamlTest, SyntaxErrorsNameTheSourceAndLine) {
  EXPECT_THAT(ErrorOf([] { Parse("a: [1, 2\nb: 3", "bad.yaml"); }), HasSubstr("bad.yaml: line"));
}

TEST(YamlTest, NumbersRoundTripExactly) {
  for (const double x :
       {0.1, 1.0 / 3.0, -2.5e-300, 6.02214076e23, 0.0, std::numeric_limits<double>::denorm_min()}) {
    const YAML::Node node = Parse(Emit(VectorNode(Eigen::Vector2d(x, -x))), "t");
    EXPECT_EQ(ReadVector(node, "v", 2), Eigen::Vector2d(x, -x));
  }
}

}  // namespace
}  // namespace oat::yaml

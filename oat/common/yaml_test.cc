#include "oat/common/yaml.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <limits>
#include <string>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/limits.h"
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
  // A scalar or a sequence where a map is required (the config fuzzer's find: yaml-cpp's
  // operator[] throws its own exception on them).
  const YAML::Node list = Parse("methods: [random, [1, 2]]", "t");
  EXPECT_THAT(ErrorOf([&] { Require(list["methods"][0], "name", "methods[0]"); }),
              HasSubstr("methods[0]: expected a map with the key 'name', got a scalar"));
  EXPECT_THAT(ErrorOf([&] { Require(list["methods"][1], "name", "methods[1]"); }),
              HasSubstr("methods[1]: expected a map with the key 'name', got a sequence"));
  const YAML::Node duplicate = Parse("order: 5\norder: 4", "t");
  EXPECT_THAT(ErrorOf([&] { CheckKeys(duplicate, "cfg", {"order"}); }),
              HasSubstr("cfg.order: duplicate key"));
  const YAML::Node complex_key = Parse("? [a, b]\n: 1", "t");
  EXPECT_THAT(ErrorOf([&] { CheckKeys(complex_key, "cfg", {"order"}); }), HasSubstr("plain names"));
}

TEST(YamlTest, SyntaxErrorsNameTheSourceAndLine) {
  EXPECT_THAT(ErrorOf([] { Parse("a: [1, 2\nb: 3", "bad.yaml"); }), HasSubstr("bad.yaml: line"));
}

TEST(YamlTest, ASecondDocumentIsRefusedNamingTheSourceAndLine) {
  EXPECT_EQ(ErrorOf([] { Parse("a: 1\n---\nb: 2\n", "two.yaml"); }),
            "two.yaml: line 2: a second YAML document starts here: a file holds one document "
            "(the rest would be ignored)");
  EXPECT_THAT(ErrorOf([] { Parse("a: 1\n...\n---\nb: 2\n", "t"); }), HasSubstr("t: line 3:"));
  // One document, with its optional markers, is fine; so is an empty text.
  EXPECT_EQ(Parse("---\na: 1\n...\n", "t")["a"].as<int>(), 1);
  EXPECT_TRUE(Parse("", "t").IsNull());
}

TEST(YamlTest, ARecursiveAliasIsAnErrorNotACrash) {
  EXPECT_EQ(ErrorOf([] { Parse("selfref: &s [*s]\n", "calibration.yaml"); }),
            "calibration.yaml: line 1, column 14: alias '*s' refers to a node that contains it "
            "(a recursive alias): a node may only repeat a node that is complete");
  EXPECT_THAT(ErrorOf([] { Parse("a: &m {b: [1, {c: *m}]}\n", "t"); }),
              HasSubstr("alias '*m' refers to a node that contains it"));
  // An alias to a complete node is fine, and reads as that node.
  const YAML::Node root = Parse("a: &p [1, 2]\nb: *p\nc: &s 3\nd: [*s, *s]\n", "t");
  EXPECT_EQ(ReadVector(root["b"], "b", 2), Eigen::Vector2d(1, 2));
  EXPECT_EQ(ReadVector(root["d"], "d", 2), Eigen::Vector2d(3, 3));
}

TEST(YamlTest, NestedAliasesAreRefusedAtOnceByTheNodesTheyRepeat) {
  // "Billion laughs": 10 levels of 10 aliases each stand for 1e10 nodes in 600 bytes; the
  // sixth level (1e6 x's) passes the bound.
  std::string text = "l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int level = 1; level < 10; ++level) {
    // Appended piece by piece: GCC 12 at -O3 warns (stringop-overflow, a false positive)
    // on the temporaries of "l" + std::to_string(level) + ...
    const std::string name = std::to_string(level);
    const std::string previous = std::to_string(level - 1);
    text.append("l").append(name).append(": &l").append(name).append(" [");
    for (int i = 0; i < 10; ++i) text.append(i ? ", *l" : "*l").append(previous);
    text.append("]\n");
  }
  const auto start = std::chrono::steady_clock::now();
  const std::string error = ErrorOf([&] { Parse(text, "laughs.yaml"); });
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
  EXPECT_THAT(error, HasSubstr("laughs.yaml: line 6, column "));
  EXPECT_THAT(error, HasSubstr(": more than 1e+06 nodes by here, every alias counted as the "
                               "nodes it repeats (a reader walks it that often); the limit is "
                               "1e+06 nodes, about 500 MB loaded (docs/file_formats.md, "));
  // Five levels (1e5 nodes) are within the bound.
  text.resize(text.find("l5:"));
  Parse(text, "t");
}

TEST(YamlTest, NestingDeeperThanTheLimitNamesTheSourceAndTheDepth) {
  const auto nested = [](int depth) {
    return "a: " + std::string(static_cast<size_t>(depth), '[') +
           std::string(static_cast<size_t>(depth), ']') + "\n";
  };
  Parse(nested(limits::kMaxYamlDepth - 1), "t");  // the map is the first level
  EXPECT_EQ(ErrorOf([&] { Parse(nested(limits::kMaxYamlDepth), "deep.yaml"); }),
            "deep.yaml: line 1, column 67: nested 65 levels deep; the limit is 64 levels "
            "(docs/file_formats.md, \"Limits\")");
  // Far deeper than yaml-cpp's own guard (2000 levels, "bad file"): still this message.
  EXPECT_THAT(ErrorOf([&] { Parse(nested(5000), "deep.yaml"); }),
              HasSubstr("deep.yaml: line 1, column 67: nested 65 levels deep"));
}

TEST(YamlTest, ParseFileRefusesAFileLargerThanItsCapBeforeReadingIt) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "oat_yaml_test_cap.yaml").string();
  WriteFileAtomically(path, "a: 1\nb: 2\n");
  EXPECT_EQ(ParseFile(path, 100)["b"].as<int>(), 2);
  EXPECT_THAT(ErrorOf([&] { ParseFile(path, 5); }), HasSubstr(path));
  EXPECT_THAT(ErrorOf([&] { ParseFile(path, 5); }), HasSubstr("10 bytes"));
  std::filesystem::remove(path);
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

#pragma once

/// Strict YAML reading. Every reader names the offending field ("where.key[3]") and the
/// offending value in its error; unknown keys are errors, never silently ignored.
///
///     const YAML::Node root = oat::yaml::Parse(text, "traj.yaml");
///     oat::yaml::CheckKeys(root, "traj.yaml", {"order", "t0"});
///     const int order = oat::yaml::ReadInt(oat::yaml::Require(root, "order", "traj.yaml"),
///                                          "traj.yaml: order");

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "oat/common/limits.h"

namespace oat::yaml {

/// Parses `text`; syntax errors become Error("<source>: line L, column C: ..."). Before any
/// node is built, refuses (naming the source and the line) what the limits do not admit
/// (docs/file_formats.md, "Limits"): a second document, nesting deeper than
/// limits::kMaxYamlDepth, an alias inside the node it names (`a: &s [*s]`), and more than
/// limits::kMaxYamlNodes nodes with every alias counted as the nodes it repeats (a
/// kilobyte of nested aliases, "billion laughs", is refused at once).
YAML::Node Parse(const std::string& text, std::string_view source);

/// Parses the file at `path` (missing or unreadable files give Error naming the path), of at
/// most `max_bytes` (checked before reading: the cap of its kind, limits::kMax…FileBytes).
YAML::Node ParseFile(const std::string& path,
                     std::uintmax_t max_bytes = limits::kMaxConfigFileBytes);

/// Throws unless `node` is a map whose keys are all in `allowed`.
void CheckKeys(const YAML::Node& node, std::string_view where,
               std::initializer_list<std::string_view> allowed);
void CheckKeys(const YAML::Node& node, std::string_view where,
               const std::vector<std::string_view>& allowed);

/// node[key], throwing "<where>: missing required key 'key'" if absent.
YAML::Node Require(const YAML::Node& node, std::string_view key, std::string_view where);

/// Joins a field path: Field("a", "b") == "a.b"; Field("", "b") == "b"; a file-level
/// prefix ends in ':' and is kept apart: Field("cfg.yaml:", "b") == "cfg.yaml: b".
std::string Field(std::string_view where, std::string_view key);

/// Typed scalar readers; `field` is the full field name used in errors. Numbers must be
/// finite (.nan and .inf are rejected by name); integers must be integral and in range.
double ReadDouble(const YAML::Node& node, std::string_view field);
int ReadInt(const YAML::Node& node, std::string_view field);
std::uint64_t ReadUint64(const YAML::Node& node, std::string_view field);
bool ReadBool(const YAML::Node& node, std::string_view field);
std::string ReadString(const YAML::Node& node, std::string_view field);
/// A sequence of exactly `size` finite numbers.
Eigen::VectorXd ReadVector(const YAML::Node& node, std::string_view field, int size);

/// Emits `node` as block-style YAML.
std::string Emit(const YAML::Node& node);

/// A scalar node holding the shortest decimal form of `value` that reads back to the same
/// double (FormatShortest, oat/common/format.h), so files round-trip exactly and stay
/// readable.
YAML::Node Number(double value);

/// A flow-style sequence of Number(v(i)).
YAML::Node VectorNode(const Eigen::VectorXd& v);

}  // namespace oat::yaml

#pragma once
/// Strict YAML reading for every tofarm file (camera, arm, scene, calibration).
///
/// A `YamlNode` wraps a yaml-cpp node together with the document's name and the
/// set of keys that code has read. Readers ask for each key with its default and
/// allowed range; `CheckAllKeysUsed()` on the root then reports any key that no
/// reader asked for, so a misspelt key is an error rather than silently ignored.
/// Modules may read different keys of one map (the scene's `arm.servos.base` is
/// read by tofarm::arm and by tofarm::sim); the check runs once, at the end.
///
/// Every error is a std::invalid_argument whose message starts with
/// "<document>: <key path>: " and says what was expected.

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "tofarm/common/geometry.h"

namespace tofarm::common {

/// An inclusive range of allowed values for a number.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  /// True when `min < value <= max` is required instead of `min <= value`.
  bool exclusive_min = false;
};
/// Values strictly above zero.
inline constexpr Range kPositive{0.0, std::numeric_limits<double>::infinity(), true};
/// Values at or above zero.
inline constexpr Range kNonNegative{0.0, std::numeric_limits<double>::infinity(), false};

class YamlNode {
 public:
  /// Parses a file. Throws std::invalid_argument naming the file and the line on a syntax error,
  /// std::runtime_error when it cannot be read.
  static YamlNode LoadFile(const std::filesystem::path& path);
  /// Parses text; `document_name` is used in messages (e.g. "embedded default scene").
  /// Refuses, naming the document (and the key), a text over 16 MiB, one whose aliases expand
  /// to more than 200,000 values, nesting deeper than 64 levels and a key repeated in a map.
  static YamlNode LoadString(const std::string& text, const std::string& document_name);

  /// True when this node is a map holding `key` (with any value, null included).
  bool Has(const std::string& key) const;
  /// True when `key` is present and its value is null (`key: null` or `key: ~`).
  bool IsNull(const std::string& key) const;
  /// The map under `key`; an absent key gives an empty map (all defaults). Throws if the
  /// value is not a map.
  YamlNode Map(const std::string& key) const;
  /// The elements of the list under `key` (absent: empty). Throws if not a list.
  std::vector<YamlNode> List(const std::string& key) const;

  double Number(const std::string& key, double default_value, Range range = {}) const;
  /// A number that may be absent or null: nullopt then.
  std::optional<double> OptionalNumber(const std::string& key, Range range = {}) const;
  /// A number that must be present.
  double RequiredNumber(const std::string& key, Range range = {}) const;
  int Integer(const std::string& key, int default_value, Range range = {}) const;
  bool Bool(const std::string& key, bool default_value) const;
  /// A string; when `allowed` is not empty the value must be one of them.
  std::string String(const std::string& key, const std::string& default_value,
                     const std::vector<std::string>& allowed = {}) const;
  std::string RequiredString(const std::string& key,
                             const std::vector<std::string>& allowed = {}) const;
  /// A list of exactly three numbers.
  Vector3 Vector(const std::string& key, const Vector3& default_value, Range range = {}) const;
  Vector3 RequiredVector(const std::string& key, Range range = {}) const;
  /// A list of numbers of any length (absent: `default_value`).
  std::vector<double> Numbers(const std::string& key, const std::vector<double>& default_value,
                              Range range = {}) const;
  /// A 3 × 3 matrix written as three rows of three numbers.
  Matrix3 RequiredMatrix3(const std::string& key) const;

  /// Marks `key` (and everything below it) as read without reading it.
  void Ignore(const std::string& key) const;
  /// Throws std::invalid_argument naming the first key anywhere in the document that
  /// no reader asked for.
  void CheckAllKeysUsed() const;

  /// "document: path.to.node" for messages.
  std::string Where(const std::string& key = "") const;
  /// Throws std::invalid_argument with `Where(key) + ": " + message`.
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

  const std::string& document() const;
  const std::string& path() const { return path_; }
  const YAML::Node& raw() const { return node_; }

 private:
  struct State {
    std::string document;
    std::set<std::string> used;  // full key paths, "a.b.c"; list elements "a.b[2]"
  };
  // Refuses alias bombs, deep nesting and repeated keys (yaml.cc); throws std::invalid_argument.
  static void CheckStructure(const YAML::Node& root, const std::string& document_name);
  YamlNode(YAML::Node node, std::shared_ptr<State> state, std::string path);
  std::string ChildPath(const std::string& key) const;
  /// The scalar/sequence under `key`, marked used; nullopt when absent or null.
  std::optional<YAML::Node> Get(const std::string& key) const;
  double ToNumber(const YAML::Node& value, const std::string& key, Range range) const;
  void CheckUsed(const YAML::Node& node, const std::string& path) const;

  YAML::Node node_;
  std::shared_ptr<State> state_;
  std::string path_;
};

/// Writes `X` as a YAML map {rotation: 3 rows, translation_mm: [x, y, z]}.
void EmitTransform(YAML::Emitter& out, const RigidTransform& X);
/// Reads a map {rotation, translation_mm} into a transform; checks that the rotation is
/// orthonormal with determinant +1 (within 1e-6) and names the key otherwise.
RigidTransform ReadTransform(const YamlNode& node);

}  // namespace tofarm::common

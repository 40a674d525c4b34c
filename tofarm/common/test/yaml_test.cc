#include "tofarm/common/yaml.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>

namespace tofarm::common {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(YamlTest, ReadsValuesWithDefaults) {
  const auto root = YamlNode::LoadString(
      "a: 1.5\nn: 3\nflag: true\nname: sr4000\nv: [1, 2, 3]\nlist: [0.5, 1e3]\n"
      "m:\n  inner: -2\n",
      "doc");
  EXPECT_DOUBLE_EQ(root.Number("a", 0), 1.5);
  EXPECT_DOUBLE_EQ(root.Number("absent", 7), 7);
  EXPECT_EQ(root.Integer("n", 0), 3);
  EXPECT_TRUE(root.Bool("flag", false));
  EXPECT_EQ(root.String("name", ""), "sr4000");
  EXPECT_EQ(root.RequiredVector("v"), Vector3(1, 2, 3));
  EXPECT_EQ(root.Numbers("list", {}), (std::vector<double>{0.5, 1000}));
  EXPECT_DOUBLE_EQ(root.Map("m").Number("inner", 0), -2);
  EXPECT_FALSE(root.OptionalNumber("absent").has_value());
  EXPECT_NO_THROW(root.CheckAllKeysUsed());
}

TEST(YamlTest, ErrorsNameDocumentAndKeyPath) {
  const auto root = YamlNode::LoadString(
      "camera:\n  fx_px: -3\n  width_px: 17.5\n  name: abc\n  on: maybe\n  word: x1\n"
      "  n: null\n  tiny: 1e-320\n  huge: 1e400\n  inf: .inf\n",
      "cam.yaml");
  const YamlNode cam = root.Map("camera");
  EXPECT_EQ(ErrorOf([&] { cam.Number("fx_px", 1, kPositive); }),
            "cam.yaml: camera.fx_px: value -3 is out of range; allowed > 0");
  EXPECT_EQ(ErrorOf([&] {
              cam.Number("fx_px", 1, {0, 10});
            }),
            "cam.yaml: camera.fx_px: value -3 is out of range; allowed [0, 10]");
  EXPECT_EQ(ErrorOf([&] { cam.Integer("width_px", 1); }),
            "cam.yaml: camera.width_px: expected a whole number, got '17.5'");
  EXPECT_EQ(ErrorOf([&] {
              cam.String("name", "", {"sr4000", "kinect"});
            }),
            "cam.yaml: camera.name: unknown value 'abc'; allowed: sr4000, kinect");
  EXPECT_EQ(ErrorOf([&] { cam.Bool("on", false); }),
            "cam.yaml: camera.on: expected true or false, got 'maybe'");
  EXPECT_EQ(ErrorOf([&] { cam.Number("word", 0); }),
            "cam.yaml: camera.word: expected a number, got 'x1'");
  EXPECT_EQ(ErrorOf([&] { cam.Number("n", 0); }),
            "cam.yaml: camera.n: expected a number, got null");
  EXPECT_EQ(ErrorOf([&] { cam.RequiredNumber("absent"); }),
            "cam.yaml: camera.absent: is required (a number)");
  // A tiny but finite number is a number (it underflows to a subnormal).
  EXPECT_GT(cam.Number("tiny", 1), 0.0);
  EXPECT_LT(cam.Number("tiny", 1), 1e-300);
  EXPECT_EQ(ErrorOf([&] { cam.Number("huge", 0); }),
            "cam.yaml: camera.huge: expected a finite number, got '1e400'");
  EXPECT_EQ(ErrorOf([&] { cam.Number("inf", 0); }),
            "cam.yaml: camera.inf: expected a number, got '.inf'");
}

TEST(YamlTest, SyntaxErrorNamesLine) {
  const std::string msg =
      ErrorOf([] { YamlNode::LoadString("a: 1\nb: [1, 2\nc: 3\n", "bad.yaml"); });
  EXPECT_EQ(msg.rfind("bad.yaml: YAML syntax error at line ", 0), 0u) << msg;
  EXPECT_EQ(ErrorOf([] { YamlNode::LoadString("- 1\n- 2\n", "list.yaml"); }),
            "list.yaml: expected a map of keys at the top level");
  EXPECT_NO_THROW(YamlNode::LoadString("", "empty.yaml").CheckAllKeysUsed());
}

TEST(YamlTest, UnknownKeysAreReportedWithTheirPath) {
  auto root = YamlNode::LoadString("a: 1\nm:\n  x: 1\n  typo: 2\n", "doc");
  root.Number("a", 0);
  root.Map("m").Number("x", 0);
  EXPECT_EQ(ErrorOf([&] { root.CheckAllKeysUsed(); }), "doc: m.typo: unknown key");

  auto lists = YamlNode::LoadString("items:\n  - {k: 1}\n  - {k: 2, extra: 3}\n", "doc");
  for (const auto& item : lists.List("items")) item.Number("k", 0);
  EXPECT_EQ(ErrorOf([&] { lists.CheckAllKeysUsed(); }), "doc: items[1].extra: unknown key");

  auto ignored = YamlNode::LoadString("notes:\n  a: [1, {b: 2}]\nz: 1\n", "doc");
  ignored.Ignore("notes");
  EXPECT_EQ(ErrorOf([&] { ignored.CheckAllKeysUsed(); }), "doc: z: unknown key");
  ignored.Number("z", 0);
  EXPECT_NO_THROW(ignored.CheckAllKeysUsed());
}

TEST(YamlTest, ListsVectorsAndMatrices) {
  const auto root = YamlNode::LoadString(
      "v2: [1, 2]\nvs: [1, a, 3]\nm: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\nbad_m: [[1, 0], [0, 1]]\n"
      "notlist: 3\n",
      "doc");
  EXPECT_EQ(ErrorOf([&] { root.RequiredVector("v2"); }), "doc: v2: expected a list of 3 numbers");
  EXPECT_EQ(ErrorOf([&] { root.RequiredVector("vs"); }), "doc: vs[1]: expected a number, got 'a'");
  EXPECT_TRUE(root.RequiredMatrix3("m").isIdentity());
  EXPECT_EQ(ErrorOf([&] { root.RequiredMatrix3("bad_m"); }),
            "doc: bad_m: expected 3 rows of 3 numbers");
  EXPECT_EQ(ErrorOf([&] { root.List("notlist"); }), "doc: notlist: expected a list");
  EXPECT_EQ(ErrorOf([&] { root.Map("notlist"); }), "doc: notlist: expected a map of keys");
  EXPECT_EQ(root.Vector("absent", Vector3(4, 5, 6)), Vector3(4, 5, 6));
}

TEST(YamlTest, TransformRoundTrip) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
    const RigidTransform X = MakeTransform(q.toRotationMatrix(), Vector3(g(rng), g(rng), g(rng)));
    YAML::Emitter out;
    out << YAML::BeginMap << YAML::Key << "X" << YAML::Value;
    EmitTransform(out, X);
    out << YAML::EndMap;
    const auto root = YamlNode::LoadString(out.c_str(), "emitted");
    const RigidTransform back = ReadTransform(root.Map("X"));
    EXPECT_LT((back.matrix() - X.matrix()).cwiseAbs().maxCoeff(), 1e-12) << out.c_str();
    EXPECT_NO_THROW(root.CheckAllKeysUsed());
  }
  const auto bad = YamlNode::LoadString(
      "X: {rotation: [[1, 0, 0], [0, 1, 0], [0, 0, -1]], translation_mm: [0, 0, 0]}\n", "doc");
  EXPECT_EQ(ErrorOf([&] { ReadTransform(bad.Map("X")); }),
            "doc: X.rotation: is not a rotation matrix (orthonormal, determinant +1)");
}

// Issue #15: a 422-byte alias bomb took 52 s and 4 GB, then std::bad_alloc with no file named.
TEST(YamlNodeTest, AliasBombsDeepNestingAndRepeatedKeysAreRefused) {
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 10; ++i) {
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) bomb += std::string(k ? ", " : "") + "*a" + std::to_string(i - 1);
    bomb += "]\n";
  }
  try {
    YamlNode::LoadString("ignored:\n  " + bomb.substr(0, 0) + "x: 1\n" + bomb, "bomb.yaml");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bomb.yaml: more than 200000 values"), std::string::npos) << e.what();
  }
  std::string deep = "a: ";
  for (int i = 0; i < 80; ++i) deep += "[";
  for (int i = 0; i < 80; ++i) deep += "]";
  try {
    YamlNode::LoadString(deep + "\n", "deep.yaml");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nested deeper than 64"), std::string::npos) << e.what();
  }
  // Deeper than yaml-cpp's own guard: it was reported as a syntax error, "bad file".
  try {
    YamlNode::LoadString("a: " + std::string(100000, '[') + "\n", "deeper.yaml");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("deeper.yaml: line ", 0), 0u) << msg;
    EXPECT_NE(msg.find(": nested deeper than 64 levels"), std::string::npos) << msg;
  }
  try {
    YamlNode::LoadString("camera:\n  roll_deg: 1\n  fx_px: 3\n  roll_deg: 2\n", "dup.yaml");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "dup.yaml: camera.roll_deg: the key is given twice (lines 2 and 4)");
  }
  EXPECT_THROW(YamlNode::LoadString(std::string(17u << 20, ' '), "big.yaml"), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::common

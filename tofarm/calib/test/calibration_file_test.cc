#include "tofarm/calib/calibration_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "tofarm/common/file_io.h"

namespace tofarm::calib {
namespace {

using common::Vector3;

Calibration MakeCalibration(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Calibration c;
  c.arm = arm::Al5dPreset();
  const Vector3 axis = Vector3(u(rng), u(rng), u(rng)).normalized();
  c.X_CB = common::MakeTransform(Eigen::AngleAxisd(2.0 * u(rng), axis).toRotationMatrix(),
                                 Vector3(0.1 * u(rng), 0.2 * u(rng), 1.0 + 0.3 * u(rng)));
  c.X_CB_rotation_sigma_deg = Vector3(0.01, 0.02, 0.03);
  c.X_CB_translation_sigma_mm = Vector3(0.1, 0.2, 0.3);
  c.arm.geometry.shoulder_elbow = 0.1465 + 1e-3 * u(rng);
  c.arm.geometry.tool_target = 0.0612;
  c.geometry_sigma.refined = true;
  c.geometry_sigma.elbow_wrist_mm = 0.12;
  for (int j = 0; j < arm::kJointCount; ++j) {
    c.arm.servos[j].gain_deg_per_us = 0.09 * (1 + 0.08 * u(rng));
    c.arm.servos[j].offset_deg += 8 * u(rng);
    c.servos[j].calibrated = j < 3;
    c.servos[j].r2 = 0.9999;
    c.servos[j].residual_rms_deg = 0.05;
    c.servos[j].points_used = 9;
    c.servos[j].gain_sigma_deg_per_us = 1e-5;
    c.servos[j].offset_sigma_deg = 0.01;
  }
  c.servos[1].rejected.push_back({1900, 4.01, "residual 4.01 deg > 5 sigma"});
  c.refinement = {true, 1234.5, 0.25, 12, 580, 0.3, 0.9, "Function tolerance reached."};
  c.refinement.weighting = "covariance";
  c.refinement.bias_floor_mm = 0.1;
  c.refinement.tool_wrist_correlation = 0.5;
  c.procedure = {58, 58, 50, 1450, 1, 58 * (1 + 25 / 30.0), {{"probe", 10.5}, {"wrist_sweep", 12.25}}};
  c.validation_rms_mm = 0.61;
  c.validation_max_mm = 1.4;
  c.validation_poses = 8;
  c.created = "2026-12-13T08:00:00Z";
  c.source = "synthetic";
  return c;
}

TEST(CalibrationFileTest, RoundTripKeepsEveryField) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const Calibration a = MakeCalibration(seed);
    const Calibration b = CalibrationFromYaml(CalibrationToYaml(a), "test");
    EXPECT_LT((b.X_CB.matrix() - a.X_CB.matrix()).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_NEAR(b.arm.geometry.shoulder_elbow, a.arm.geometry.shoulder_elbow, 1e-12);
    ASSERT_TRUE(b.arm.geometry.tool_target.has_value());
    EXPECT_NEAR(*b.arm.geometry.tool_target, 0.0612, 1e-12);
    EXPECT_EQ(b.X_CB_rotation_sigma_deg, a.X_CB_rotation_sigma_deg);
    EXPECT_EQ(b.X_CB_translation_sigma_mm, a.X_CB_translation_sigma_mm);
    EXPECT_TRUE(b.geometry_sigma.refined);
    EXPECT_DOUBLE_EQ(b.geometry_sigma.elbow_wrist_mm, 0.12);
    for (int j = 0; j < arm::kJointCount; ++j) {
      EXPECT_NEAR(b.arm.servos[j].gain_deg_per_us, a.arm.servos[j].gain_deg_per_us, 1e-12);
      EXPECT_NEAR(b.arm.servos[j].offset_deg, a.arm.servos[j].offset_deg, 1e-10);
      EXPECT_EQ(b.arm.servos[j].channel, a.arm.servos[j].channel);
      EXPECT_EQ(b.arm.servos[j].min_us, a.arm.servos[j].min_us);
      EXPECT_EQ(b.arm.servos[j].max_angle_deg, a.arm.servos[j].max_angle_deg);
      EXPECT_EQ(b.servos[j].calibrated, a.servos[j].calibrated);
      EXPECT_EQ(b.servos[j].points_used, 9);
      EXPECT_DOUBLE_EQ(b.servos[j].r2, 0.9999);
    }
    ASSERT_EQ(b.servos[1].rejected.size(), 1u);
    EXPECT_EQ(b.servos[1].rejected[0].pulse_us, 1900);
    EXPECT_EQ(b.servos[1].rejected[0].reason, a.servos[1].rejected[0].reason);
    EXPECT_TRUE(b.refinement.converged);
    EXPECT_EQ(b.refinement.iterations, 12);
    EXPECT_EQ(b.refinement.message, a.refinement.message);
    EXPECT_EQ(b.refinement.weighting, "covariance");
    EXPECT_DOUBLE_EQ(b.refinement.bias_floor_mm, 0.1);
    EXPECT_DOUBLE_EQ(b.refinement.tool_wrist_correlation, 0.5);
    EXPECT_EQ(b.procedure.captures, 58);
    EXPECT_EQ(b.procedure.frames, 1450);
    EXPECT_EQ(b.procedure.phases_s, a.procedure.phases_s);
    EXPECT_DOUBLE_EQ(b.validation_max_mm, 1.4);
    EXPECT_EQ(b.validation_poses, 8);
    EXPECT_EQ(b.source, "synthetic");
    // A second round trip is textually identical.
    EXPECT_EQ(CalibrationToYaml(b), CalibrationToYaml(a));
  }
}

TEST(CalibrationFileTest, RecordsTheVersionThatMadeIt) {
  Calibration a = MakeCalibration(1);
  EXPECT_EQ(a.tofarm_version, common::kVersion);
  const std::string text = CalibrationToYaml(a);
  EXPECT_NE(text.find(std::string("tofarm_version: ") + common::kVersion), std::string::npos) << text;
  a.tofarm_version = "9.8.7";
  EXPECT_EQ(CalibrationFromYaml(CalibrationToYaml(a), "test").tofarm_version, "9.8.7");
  // The key is optional: a file written before it existed reads with an empty version.
  a.tofarm_version.clear();
  const std::string old = CalibrationToYaml(a);
  EXPECT_EQ(old.find("tofarm_version"), std::string::npos);
  EXPECT_EQ(CalibrationFromYaml(old, "test").tofarm_version, "");
}

TEST(CalibrationFileTest, ThreeTargetModeWritesNullToolTarget) {
  Calibration a = MakeCalibration(9);
  a.arm.geometry.tool_target.reset();
  const std::string yaml = CalibrationToYaml(a);
  EXPECT_NE(yaml.find("tool_target_mm: ~"), std::string::npos) << yaml;
  EXPECT_FALSE(CalibrationFromYaml(yaml, "test").arm.geometry.tool_target.has_value());
}

// Replaces the first occurrence of `from` (which must exist) in the serialised calibration.
std::string Edit(const std::string& yaml, const std::string& from, const std::string& to) {
  const auto at = yaml.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  std::string out = yaml;
  out.replace(at, from.size(), to);
  return out;
}

void ExpectRejected(const std::string& yaml, const std::string& message_part) {
  try {
    CalibrationFromYaml(yaml, "cal.yaml");
    ADD_FAILURE() << "accepted; expected an error containing: " << message_part;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(message_part), std::string::npos) << e.what();
  }
}

// Issue #19: the optional range_error block round-trips; a file without it (every file
// before it existed) reads as no correction, and writes no block.
TEST(CalibrationFileTest, RangeErrorBlockRoundTripsAndIsOptional) {
  Calibration a = MakeCalibration(4);
  const std::string without = CalibrationToYaml(a);
  EXPECT_EQ(without.find("range_error"), std::string::npos);
  EXPECT_FALSE(CalibrationFromYaml(without, "test").range_error.active());
  a.range_error.model = tof::RangeModel::kCyclic;
  a.range_error.offset = 0.0042;
  a.range_error.cyclic_sin = 0.0049;
  a.range_error.cyclic_cos = -0.0011;
  a.range_error.period = 1.2491;
  a.range_error.sigma = {0.0003, 0.0002, 0.0001};
  const std::string with = CalibrationToYaml(a);
  const Calibration b = CalibrationFromYaml(with, "test");
  EXPECT_EQ(b.range_error.model, tof::RangeModel::kCyclic);
  EXPECT_NEAR(b.range_error.offset, 0.0042, 1e-12);
  EXPECT_NEAR(b.range_error.cyclic_sin, 0.0049, 1e-12);
  EXPECT_NEAR(b.range_error.cyclic_cos, -0.0011, 1e-12);
  EXPECT_NEAR(b.range_error.period, 1.2491, 1e-12);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(b.range_error.sigma[i], a.range_error.sigma[i], 1e-12);
  EXPECT_EQ(CalibrationToYaml(b), with);
  // An offset-only model may not carry cyclic terms; a wrong model name is named.
  a.range_error.model = tof::RangeModel::kOffset;
  a.range_error.cyclic_sin = a.range_error.cyclic_cos = 0;
  const std::string offset = CalibrationToYaml(a);
  EXPECT_EQ(CalibrationFromYaml(offset, "test").range_error.model, tof::RangeModel::kOffset);
  ExpectRejected(Edit(offset, "cyclic_sin_mm: 0", "cyclic_sin_mm: 2"), "range_error.cyclic_sin_mm");
  ExpectRejected(Edit(offset, "model: offset", "model: full"), "range_error.model");
  ExpectRejected(Edit(offset, "period_mm: ", "period_mm: -"), "range_error.period_mm");
}

TEST(CalibrationFileTest, ErrorsNameTheKey) {
  const std::string yaml = CalibrationToYaml(MakeCalibration(3));
  ExpectRejected(Edit(yaml, "format: tofarm-calibration/1", "format: tofarm-calibration/2"),
                 "cal.yaml: format: is \"tofarm-calibration/2\"");
  ExpectRejected(Edit(yaml, "format: tofarm-calibration/1", "formt: tofarm-calibration/1"),
                 "format");
  ExpectRejected(Edit(yaml, "  shoulder_elbow: ", "  shoulder_elbw: "), "links_mm");
  ExpectRejected(Edit(yaml, "  r2: ", "  r_squared: "), "servos.base.r_squared");
  ExpectRejected(Edit(yaml, "gain_deg_per_us: ", "gain_deg_per_us: 0 #"),
                 "servos.base.gain_deg_per_us");
  ExpectRejected(Edit(yaml, "validation:", "validaton:"), "validation");
  ExpectRejected(Edit(yaml, "  base:", "  bass:"), "servos.base");
  ExpectRejected(Edit(yaml, "  rms_mm: ", "  rms_mm: -"), "validation.rms_mm");
  ExpectRejected(Edit(yaml, "weighting: covariance", "weighting: gls"), "refinement.weighting");
  ExpectRejected(Edit(yaml, "tool_wrist_correlation: 0.5", "tool_wrist_correlation: 1.5"),
                 "refinement.tool_wrist_correlation");
}

// Issue #10: the servo block is read by the arm file's reader (arm::ReadServoMap), with its
// rules: two servos on one channel, or a pulse limit outside the SSC-32's 500–2500 µs, are
// refused (before, a calibration with min_us: 100 made `tofarm ik` answer 278 µs).
TEST(CalibrationFileTest, ServoBlockFollowsTheArmFilesRules) {
  const std::string yaml = CalibrationToYaml(MakeCalibration(3));
  ExpectRejected(Edit(yaml, "channel: 1", "channel: 0"), "servos.shoulder.channel");
  ExpectRejected(Edit(yaml, "channel: 1", "channel: 0"), "already used by servos.base");
  ExpectRejected(Edit(yaml, "min_us: 500", "min_us: 100"), "servos.base.min_us");
  ExpectRejected(Edit(yaml, "max_us: 2500", "max_us: 2600"), "servos.base.max_us");
  ExpectRejected(Edit(yaml, "gain_deg_per_us: ", "gain_deg_per_us: 5 #"), "servos.base.gain_deg_per_us");
  ExpectRejected(Edit(yaml, "max_angle_deg: 90", "max_angle_deg: 300"), "360");
  ExpectRejected(Edit(yaml, "table_below_base_mm: 70", "table_below_base_mm: lots"),
                 "workspace.table_below_base_mm");
}

TEST(CalibrationFileTest, WorkspaceRoundTripsAndMayBeSwitchedOff) {
  Calibration c = MakeCalibration(5);
  c.arm.workspace.table_below_base = 0.0825;
  c.arm.workspace.behind_base.reset();
  const Calibration back = CalibrationFromYaml(CalibrationToYaml(c), "cal.yaml");
  ASSERT_TRUE(back.arm.workspace.table_below_base.has_value());
  EXPECT_NEAR(*back.arm.workspace.table_below_base, 0.0825, 1e-12);
  EXPECT_FALSE(back.arm.workspace.behind_base.has_value());
  // A file without the block keeps the preset's workspace.
  std::string yaml = CalibrationToYaml(MakeCalibration(6));
  const std::size_t a = yaml.find("workspace:");
  const std::size_t b = yaml.find("servos:");
  ASSERT_NE(a, std::string::npos);
  yaml.erase(a, b - a);
  const Calibration old = CalibrationFromYaml(yaml, "cal.yaml");
  EXPECT_EQ(old.arm.workspace.table_below_base, arm::Workspace{}.table_below_base);
}

TEST(CalibrationFileTest, NonRotationIsRejected) {
  Calibration a = MakeCalibration(4);
  a.X_CB.linear() *= 1.01;
  ExpectRejected(CalibrationToYaml(a), "X_CB.rotation");
}

TEST(CalibrationFileTest, SaveThenLoadAndFailedSaveKeepsOldFile) {
  const auto dir = std::filesystem::temp_directory_path() / "tofarm_calibration_file_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "calibration.yaml";
  const Calibration a = MakeCalibration(5);
  SaveCalibration(a, path);
  const Calibration b = LoadCalibration(path);
  EXPECT_NEAR(b.validation_rms_mm, a.validation_rms_mm, 1e-12);
  // Saving into a folder that does not exist fails without touching anything.
  EXPECT_THROW(SaveCalibration(a, dir / "missing" / "calibration.yaml"), std::runtime_error);
  EXPECT_EQ(common::ReadFile(path), CalibrationToYaml(a));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tofarm::calib

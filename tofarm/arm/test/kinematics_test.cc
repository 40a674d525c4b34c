#include "tofarm/arm/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>

#include "tofarm/common/units.h"

namespace tofarm::arm {
namespace {

using common::DegToRad;
using common::kPi;
using common::Vector3;

constexpr double kExact = 1e-12;  // m: FK(IK(x)) = x to 1e-9 mm

bool Contains(const std::string& s, const std::string& piece) {
  return s.find(piece) != std::string::npos;
}

// The gripper direction SolveIk aims for: pitch above the horizontal, the horizontal pointing
// from the base axis towards the target.
Vector3 GripperDirection(const Vector3& target, double pitch, double yaw_on_axis = 0) {
  const double r = std::hypot(target.x(), target.y());
  const Vector3 radial = r > 1e-12 ? Vector3(target.x() / r, target.y() / r, 0)
                                   : Vector3(std::cos(yaw_on_axis), std::sin(yaw_on_axis), 0);
  return std::cos(pitch) * radial + std::sin(pitch) * Vector3::UnitZ();
}

// Checks that q puts the tool centre point at `target` with the gripper along `pitch`.
void ExpectReaches(const ArmModel& arm, const JointAngles& q, const Vector3& target, double pitch,
                   const std::string& what, double yaw_on_axis = 0) {
  const ArmPoints p = ForwardKinematics(arm.geometry, q);
  EXPECT_LT((p.tcp - target).norm(), kExact) << what;
  const Vector3 g = (p.tcp - p.wrist) / arm.geometry.wrist_tool;
  EXPECT_LT((g - GripperDirection(target, pitch, yaw_on_axis)).norm(), 1e-9) << what;
  EXPECT_NEAR((p.elbow - p.shoulder).norm(), arm.geometry.shoulder_elbow, kExact) << what;
  EXPECT_NEAR((p.wrist - p.elbow).norm(), arm.geometry.elbow_wrist, kExact) << what;
}

// An arm whose joints and pulses allow every angle, to test the geometry alone.
ArmModel UnlimitedArm() {
  ArmModel arm = Al5dPreset();
  for (ServoMap& s : arm.servos) {
    s.min_angle_deg = -180;
    s.max_angle_deg = 180;
    s.gain_deg_per_us = 0.18;  // 500–2500 µs spans 360°
    s.offset_deg = 0;
  }
  return arm;
}

// The arm's one FK (ForwardKinematicsT) against the formulation the calibration's residuals
// used before it shared that FK: in-plane radial and height sums of the links, then the
// target offset along the plane's normal, with std::sin and std::cos.
TEST(ForwardKinematicsTest, MatchesTheFormerInPlaneFormulationTo1e12) {
  ArmGeometry g = Al5dPreset().geometry;
  g.shoulder_elbow = 0.1491;
  g.target_offset = 0.0413;
  g.tool_target = 0.0587;
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    const JointAngles q{u(rng), u(rng), u(rng), u(rng)};
    const ArmPoints p = ForwardKinematics(g, q);
    const double a1 = q.shoulder, a2 = a1 + q.elbow, a3 = a2 + q.wrist;
    auto in_plane = [&](double r, double h) {
      return Vector3(r * std::cos(q.base) - g.target_offset * std::sin(q.base),
                     r * std::sin(q.base) + g.target_offset * std::cos(q.base), h);
    };
    const double r1 = g.shoulder_elbow * std::cos(a1), h1 = g.shoulder_elbow * std::sin(a1);
    const double r2 = r1 + g.elbow_wrist * std::cos(a2), h2 = h1 + g.elbow_wrist * std::sin(a2);
    const Vector3 expected[4] = {in_plane(0, 0), in_plane(r1, h1), in_plane(r2, h2),
                                 in_plane(r2 + *g.tool_target * std::cos(a3),
                                          h2 + *g.tool_target * std::sin(a3))};
    for (const Target t : kAllTargets) {
      worst = std::max(worst, (*p.target(t) - expected[static_cast<int>(t)]).norm());
    }
    const Vector3 tcp(std::cos(q.base) * (r2 + g.wrist_tool * std::cos(a3)),
                      std::sin(q.base) * (r2 + g.wrist_tool * std::cos(a3)),
                      h2 + g.wrist_tool * std::sin(a3));
    worst = std::max(worst, (p.tcp - tcp).norm());
  }
  EXPECT_LT(worst, 1e-12);
  g.tool_target.reset();
  EXPECT_EQ(ForwardKinematics(g, {}).target(Target::kTool), nullptr);
}

// Issue #15: a target wider than the number formatter's buffer (1e70 m) gave a reason with
// 64 bytes of uninitialised memory, not valid UTF-8 in `tofarm ik --json`.
TEST(SolveIkTest, HugeTargetsGiveAReadableReason) {
  for (const double x : {1e70, -1e300, 1e308}) {
    const IkResult r = SolveIk(Al5dPreset(), Vector3(x, 0, 0), 0.0);
    EXPECT_FALSE(r.reachable);
    EXPECT_NE(r.reason.find("mm beyond reach"), std::string::npos) << r.reason;
    EXPECT_LT(r.reason.size(), 300u) << r.reason;
    for (const char c : r.reason) {
      const unsigned char u = static_cast<unsigned char>(c);
      EXPECT_TRUE(u >= 0x20 && u != 0x7f) << "byte " << static_cast<int>(u) << " in " << r.reason;
    }
  }
}

TEST(ForwardKinematicsTest, NominalPoseAt1500Us) {
  const ArmModel arm = Al5dPreset();
  const JointAngles q = AnglesFromPulses(arm, {1500, 1500, 1500, 1500, 1500});
  EXPECT_NEAR(q.base, 0, 1e-15);
  EXPECT_NEAR(q.shoulder, kPi / 2, 1e-15);
  EXPECT_NEAR(q.elbow, -kPi / 2, 1e-15);
  EXPECT_NEAR(q.wrist, 0, 1e-15);
  const ArmPoints p = ForwardKinematics(arm.geometry, q);
  EXPECT_LT((p.shoulder - Vector3(0, 0, 0)).norm(), 1e-15);
  EXPECT_LT((p.elbow - Vector3(0, 0, 0.1465)).norm(), 1e-15);
  EXPECT_LT((p.wrist - Vector3(0.1865, 0, 0.1465)).norm(), 1e-15);
  EXPECT_LT((p.tcp - Vector3(0.2865, 0, 0.1465)).norm(), 1e-15);
  EXPECT_LT((p.shoulder_target - Vector3(0, 0.044, 0)).norm(), 1e-15);
  EXPECT_LT((p.elbow_target - Vector3(0, 0.044, 0.1465)).norm(), 1e-15);
  EXPECT_LT((p.wrist_target - Vector3(0.1865, 0.044, 0.1465)).norm(), 1e-15);
  ASSERT_TRUE(p.tool_target.has_value());
  EXPECT_LT((*p.tool_target - Vector3(0.2465, 0.044, 0.1465)).norm(), 1e-15);
}

TEST(ForwardKinematicsTest, BaseYawTurnsThePlaneAndItsNormal) {
  ArmGeometry g;
  g.tool_target = std::nullopt;
  const JointAngles q{kPi / 2, 0, 0, 0};  // everything stretched out horizontally along +y
  const ArmPoints p = ForwardKinematics(g, q);
  EXPECT_LT((p.tcp - Vector3(0, 0.433, 0)).norm(), 1e-15);
  // n = (−sin θ, cos θ, 0) = −x.
  EXPECT_LT((p.wrist_target - Vector3(-0.044, 0.333, 0)).norm(), 1e-15);
  EXPECT_FALSE(p.tool_target.has_value());
  EXPECT_NEAR(q.pitch(), 0, 0);
}

TEST(ForwardKinematicsTest, TargetsSitOnTheJointAxesAtTheOffset) {
  const ArmModel arm = Al5dPreset();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int k = 0; k < 200; ++k) {
    const JointAngles q{angle(rng), angle(rng), angle(rng), angle(rng)};
    const ArmPoints p = ForwardKinematics(arm.geometry, q);
    const Vector3 n(-std::sin(q.base), std::cos(q.base), 0);
    EXPECT_LT((p.shoulder_target - p.shoulder - 0.044 * n).norm(), 1e-15);
    EXPECT_LT((p.elbow_target - p.elbow - 0.044 * n).norm(), 1e-15);
    EXPECT_LT((p.wrist_target - p.wrist - 0.044 * n).norm(), 1e-15);
    const Vector3 g = (p.tcp - p.wrist) / 0.1;
    EXPECT_LT((*p.tool_target - p.wrist - 0.06 * g - 0.044 * n).norm(), 1e-15);
    // All joint centres lie in the arm plane, which contains the base axis.
    EXPECT_NEAR(p.wrist.dot(n), 0, 1e-15);
    EXPECT_NEAR(p.tcp.dot(n), 0, 1e-15);
    EXPECT_NEAR(g.z(), std::sin(q.pitch()), 1e-12);
  }
}

TEST(ForwardKinematicsTest, TransformPointsMapsEveryPoint) {
  const ArmModel arm = Al5dPreset();
  const JointAngles q{0.3, 1.2, -1.0, -0.4};
  const ArmPoints p_B = ForwardKinematics(arm.geometry, q);
  const common::RigidTransform X_CB = common::MakeTransform(
      Eigen::AngleAxisd(0.7, Vector3(1, 2, 3).normalized()).toRotationMatrix(),
      Vector3(0.1, -0.2, 0.9));
  const ArmPoints p_C = TransformPoints(X_CB, p_B);
  EXPECT_LT((p_C.tcp - X_CB * p_B.tcp).norm(), 1e-15);
  EXPECT_LT((p_C.shoulder - Vector3(0.1, -0.2, 0.9)).norm(), 1e-15);
  EXPECT_LT((p_C.elbow_target - X_CB * p_B.elbow_target).norm(), 1e-15);
  EXPECT_LT((*p_C.tool_target - X_CB * *p_B.tool_target).norm(), 1e-15);
  // Distances are preserved.
  EXPECT_NEAR((p_C.wrist - p_C.elbow).norm(), 0.1865, 1e-15);
}

TEST(PulseMapTest, PulsesAndAnglesRoundTrip) {
  const ArmModel arm = Al5dPreset();
  std::mt19937 rng(3);
  int checked = 0;
  for (int k = 0; k < 2000; ++k) {
    PulseWidths pulses;
    for (int i = 0; i < kJointCount; ++i) {
      const ServoMap& s = arm.servos[i];
      // Pulses whose angle is within the joint limits.
      std::uniform_real_distribution<double> us(s.PulseUs(s.min_angle_deg),
                                                s.PulseUs(s.max_angle_deg));
      pulses[i] = us(rng);
    }
    pulses[4] = 1500;
    const JointAngles q = AnglesFromPulses(arm, pulses);
    const PulsesResult back = PulsesFromAngles(arm, q);
    ASSERT_TRUE(back.pulses.has_value()) << back.violation->message();
    for (int i = 0; i < kJointCount; ++i) EXPECT_NEAR((*back.pulses)[i], pulses[i], 1e-9);
    ++checked;
  }
  EXPECT_EQ(checked, 2000);
  // The range ends themselves are accepted.
  EXPECT_TRUE(PulseFromAngle(arm, Joint::kBase, DegToRad(-90)).pulse_us.has_value());
  EXPECT_NEAR(*PulseFromAngle(arm, Joint::kBase, DegToRad(90)).pulse_us, 2500, 1e-9);
}

TEST(PulseMapTest, OutOfRangeIsRejectedNamingTheJoint) {
  ArmModel arm = Al5dPreset();
  const PulseResult r = PulseFromAngle(arm, Joint::kShoulder, DegToRad(190));
  EXPECT_FALSE(r.pulse_us.has_value());
  ASSERT_TRUE(r.violation.has_value());
  EXPECT_EQ(r.violation->joint, Joint::kShoulder);
  EXPECT_TRUE(Contains(r.violation->message(), "shoulder angle 190.0° is outside [0, 180]°"))
      << r.violation->message();

  // Joint limits wider than the pulse range: the pulse limit rejects.
  arm.servo(Joint::kElbow).min_angle_deg = -180;
  arm.servo(Joint::kElbow).min_us = 700;
  const PulseResult p = PulseFromAngle(arm, Joint::kElbow, DegToRad(-175));
  ASSERT_TRUE(p.violation.has_value());
  EXPECT_EQ(p.violation->joint, Joint::kElbow);
  EXPECT_TRUE(Contains(p.violation->message(), "elbow pulse 555.6 µs is outside [700, 2500] µs"))
      << p.violation->message();

  const PulsesResult all =
      PulsesFromAngles(arm, JointAngles{0, DegToRad(90), DegToRad(-90), DegToRad(95)});
  EXPECT_FALSE(all.pulses.has_value());
  ASSERT_TRUE(all.violation.has_value());
  EXPECT_EQ(all.violation->joint, Joint::kWrist);
  EXPECT_TRUE(Contains(all.violation->message(), "wrist")) << all.violation->message();
  // NaN never passes.
  EXPECT_FALSE(PulseFromAngle(arm, Joint::kBase, std::nan("")).pulse_us.has_value());
}

// Every candidate over a dense grid of the workspace and of pitches reaches the target, and
// IK finds a solution exactly when the wrist point is within the annulus of the two links.
TEST(SolveIkTest, ForwardOfInverseIsIdentityOverTheWorkspace) {
  const ArmModel arm = UnlimitedArm();
  const double L1 = 0.1465, L2 = 0.1865, L3 = 0.1;
  int solved = 0, unreachable = 0, candidates = 0;
  for (double pitch_deg = -90; pitch_deg <= 90; pitch_deg += 15) {
    const double pitch = DegToRad(pitch_deg);
    for (double yaw_deg = -180; yaw_deg < 180; yaw_deg += 40) {
      for (double r = 0.005; r <= 0.45; r += 0.0125) {
        for (double z = -0.35; z <= 0.45; z += 0.0125) {
          const double yaw = DegToRad(yaw_deg);
          const Vector3 target(r * std::cos(yaw), r * std::sin(yaw), z);
          const IkResult ik = SolveIk(arm, target, pitch);
          const double d = std::hypot(r - L3 * std::cos(pitch), z - L3 * std::sin(pitch));
          const bool inside = d <= L1 + L2 && d >= L2 - L1;
          if (std::abs(d - (L1 + L2)) < 1e-9 || std::abs(d - (L2 - L1)) < 1e-9) continue;
          ASSERT_EQ(!ik.candidates.empty(), inside) << target.transpose() << " " << pitch_deg;
          if (!inside) {
            ++unreachable;
            EXPECT_FALSE(ik.reachable);
            EXPECT_TRUE(Contains(ik.reason, d > L1 + L2 ? "beyond reach" : "too close"))
                << ik.reason;
            continue;
          }
          ASSERT_EQ(ik.candidates.size(), 4u);
          for (const IkSolution& c : ik.candidates) {
            ExpectReaches(arm, c.angles, target, pitch, "candidate");
            ++candidates;
          }
          ASSERT_TRUE(ik.reachable) << ik.reason;
          ExpectReaches(arm, ik.solution->angles, target, pitch, "solution");
          // The pulses reproduce the angles.
          const JointAngles q = AnglesFromPulses(arm, *ik.solution->pulses);
          ExpectReaches(arm, q, target, pitch, "from pulses");
          ++solved;
        }
      }
    }
  }
  EXPECT_GT(solved, 10000);
  EXPECT_GT(unreachable, 10000);
  EXPECT_EQ(candidates, 4 * solved);
}

TEST(SolveIkTest, BranchesAreElbowAboveAndBelowTheShoulderWristLine) {
  const ArmModel arm = UnlimitedArm();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(-0.35, 0.35), z(-0.2, 0.4), pitch(-kPi / 2, kPi / 2);
  int checked = 0;
  while (checked < 500) {
    const Vector3 target(x(rng), x(rng), z(rng));
    const double phi = pitch(rng);
    const IkResult ik = SolveIk(arm, target, phi);
    if (ik.candidates.size() != 4) continue;
    for (const IkSolution& c : ik.candidates) {
      const ArmPoints p = ForwardKinematics(arm.geometry, c.angles);
      // Height of the shoulder→wrist line at the elbow's distance from the base axis, in the
      // arm plane (r along u).
      const Vector3 u(std::cos(c.angles.base), std::sin(c.angles.base), 0);
      const double e_r = p.elbow.dot(u), w_r = p.wrist.dot(u);
      if (std::abs(w_r) < 1e-3) continue;  // vertical line: tie-break, tested separately
      const double line_z = p.wrist.z() * e_r / w_r;
      if (c.branch == ElbowBranch::kUp) {
        EXPECT_GT(p.elbow.z(), line_z - 1e-12);
      } else {
        EXPECT_LT(p.elbow.z(), line_z + 1e-12);
      }
    }
    // Order: preferred (up) then down, normal then reach-back.
    EXPECT_EQ(ik.candidates[0].branch, ElbowBranch::kUp);
    EXPECT_EQ(ik.candidates[1].branch, ElbowBranch::kDown);
    EXPECT_FALSE(ik.candidates[1].reach_back);
    EXPECT_TRUE(ik.candidates[2].reach_back);
    EXPECT_GT(std::abs(ik.candidates[0].angles.elbow - ik.candidates[1].angles.elbow), 1e-6);
    ++checked;
  }
}

TEST(SolveIkTest, PreferredBranchIsChosenWhenWithinLimits) {
  // The AL5D's elbow range [−165, 0]° rules out elbow down in front of the base, so use
  // an arm without limits.
  ArmModel arm = UnlimitedArm();
  const Vector3 target(0.25, 0.05, 0.05);
  const double pitch = DegToRad(-30);
  const IkResult up = SolveIk(arm, target, pitch);
  ASSERT_TRUE(up.reachable) << up.reason;
  EXPECT_EQ(up.solution->branch, ElbowBranch::kUp);
  EXPECT_LT(up.solution->angles.elbow, 0);
  IkOptions options;
  options.branch = ElbowBranch::kDown;
  const IkResult down = SolveIk(arm, target, pitch, options);
  ASSERT_TRUE(down.reachable) << down.reason;
  EXPECT_EQ(down.solution->branch, ElbowBranch::kDown);
  EXPECT_GT(down.solution->angles.elbow, 0);
  ExpectReaches(arm, down.solution->angles, target, pitch, "down");
  // The arm's own preference is used without options.
  arm.preferred_branch = ElbowBranch::kDown;
  EXPECT_EQ(SolveIk(arm, target, pitch).solution->branch, ElbowBranch::kDown);
}

TEST(SolveIkTest, FallsBackToTheOtherBranchAtALimit) {
  // With the AL5D's elbow range [−165, 0]° only elbow up works in front of the base.
  const ArmModel arm = Al5dPreset();
  IkOptions options;
  options.branch = ElbowBranch::kDown;
  const IkResult ik = SolveIk(arm, Vector3(0.25, 0.0, 0.05), DegToRad(-30), options);
  ASSERT_TRUE(ik.reachable) << ik.reason;
  EXPECT_EQ(ik.solution->branch, ElbowBranch::kUp);
  // Elbow down would need the shoulder below the horizontal.
  ASSERT_TRUE(ik.candidates[0].violation.has_value());
  EXPECT_EQ(ik.candidates[0].violation->joint, Joint::kShoulder);
  EXPECT_TRUE(Contains(ik.candidates[0].violation->message(), "shoulder angle -3"))
      << ik.candidates[0].violation->message();
  EXPECT_FALSE(ik.candidates[0].pulses.has_value());
}

TEST(SolveIkTest, ReachesBackForTargetsBehindTheBase) {
  const ArmModel arm = Al5dPreset();
  // Leaning back over the top: the tool centre point ends up behind the base axis.
  const JointAngles q{0.2, DegToRad(170), DegToRad(-60), DegToRad(-30)};
  const Vector3 target = ForwardKinematics(arm.geometry, q).tcp;
  ASSERT_LT(target.x(), 0);
  const double pitch = IkPitch(arm.geometry, q);
  EXPECT_NEAR(pitch, kPi - q.pitch(), 1e-12);
  const IkResult ik = SolveIk(arm, target, pitch);
  ASSERT_TRUE(ik.reachable) << ik.reason;
  EXPECT_TRUE(ik.solution->reach_back);
  // Mirrored, the elbow that bends the AL5D's way lies below the shoulder→wrist line.
  EXPECT_EQ(ik.solution->branch, ElbowBranch::kDown);
  EXPECT_NEAR(ik.solution->angles.base, q.base, 1e-12);
  EXPECT_NEAR(ik.solution->angles.shoulder, q.shoulder, 1e-12);
  EXPECT_NEAR(ik.solution->angles.elbow, q.elbow, 1e-12);
  EXPECT_NEAR(ik.solution->angles.wrist, q.wrist, 1e-12);
  ExpectReaches(arm, ik.solution->angles, target, pitch, "reach-back");
  // The yaw within the base's ±90° comes first; the normal yaw, pointing at the target, is
  // beyond it. Candidates after the chosen one are not checked unless asked for.
  ASSERT_EQ(ik.candidates.size(), 4u);
  EXPECT_TRUE(ik.candidates[0].reach_back);
  EXPECT_TRUE(ik.candidates[1].reach_back);
  EXPECT_FALSE(ik.candidates[2].reach_back);
  EXPECT_FALSE(ik.candidates[2].pulses.has_value());
  EXPECT_FALSE(ik.candidates[2].violation.has_value());
  IkOptions all;
  all.check_all_candidates = true;
  const IkResult checked = SolveIk(arm, target, pitch, all);
  ASSERT_TRUE(checked.reachable);
  EXPECT_EQ(checked.solution->branch, ik.solution->branch);
  for (int k : {2, 3}) {
    ASSERT_TRUE(checked.candidates[k].violation.has_value());
    EXPECT_EQ(checked.candidates[k].violation->joint, Joint::kBase);
    EXPECT_TRUE(Contains(checked.candidates[k].violation->message(), "outside [-90, 90]°"))
        << checked.candidates[k].violation->message();
  }

  IkOptions no_back;
  no_back.allow_reach_back = false;
  const IkResult refused = SolveIk(arm, target, pitch, no_back);
  EXPECT_FALSE(refused.reachable);
  EXPECT_EQ(refused.candidates.size(), 2u);
  EXPECT_TRUE(Contains(refused.reason, "base angle")) << refused.reason;
}

TEST(SolveIkTest, UnreachableTargetsSayWhy) {
  const ArmModel arm = Al5dPreset();
  // Wrist point 400 mm out at pitch 0: 67 mm beyond 146.5 + 186.5 mm.
  const IkResult far = SolveIk(arm, Vector3(0.5, 0, 0), 0);
  EXPECT_FALSE(far.reachable);
  EXPECT_FALSE(far.solution.has_value());
  EXPECT_TRUE(far.candidates.empty());
  EXPECT_TRUE(Contains(far.reason, "target is 67.0 mm beyond reach")) << far.reason;
  EXPECT_TRUE(Contains(far.reason, "333.0 mm")) << far.reason;

  // Wrist point on the shoulder.
  const IkResult close = SolveIk(arm, Vector3(0.1, 0, 0), 0);
  EXPECT_FALSE(close.reachable);
  EXPECT_TRUE(Contains(close.reason, "too close")) << close.reason;
  EXPECT_TRUE(Contains(close.reason, "40.0 mm")) << close.reason;
  const IkResult close2 = SolveIk(arm, Vector3(0.13, 0, 0), 0);  // wrist 30 mm out
  EXPECT_TRUE(Contains(close2.reason, "too close")) << close2.reason;

  // Wrist point 45 mm from the shoulder: the elbow must fold beyond 170°, past −165°.
  const IkResult folded = SolveIk(arm, Vector3(0.045, 0, -0.1), -kPi / 2);
  EXPECT_FALSE(folded.reachable);
  EXPECT_EQ(folded.candidates.size(), 4u);
  EXPECT_TRUE(Contains(folded.reason, "elbow angle")) << folded.reason;
  EXPECT_TRUE(Contains(folded.reason, "outside [-165, 0]°")) << folded.reason;
  for (const IkSolution& c : folded.candidates) {
    EXPECT_TRUE(c.violation.has_value());
    EXPECT_FALSE(c.pulses.has_value());
  }

  // The wrist cannot bend 120° from the horizontal forearm.
  const double pitch = DegToRad(120);
  const IkResult wrist = SolveIk(
      arm, Vector3(0.1865 + 0.1 * std::cos(pitch), 0, 0.1465 + 0.1 * std::sin(pitch)), pitch);
  EXPECT_FALSE(wrist.reachable);
  EXPECT_TRUE(Contains(wrist.reason, "wrist angle")) << wrist.reason;
}

TEST(SolveIkTest, NonFiniteInputIsUnreachable) {
  const ArmModel arm = Al5dPreset();
  const double inf = std::numeric_limits<double>::infinity();
  for (const auto& [target, pitch] :
       {std::pair{Vector3(0.2, 0, 0.1), inf}, std::pair{Vector3(0.2, 0, 0.1), std::nan("")},
        std::pair{Vector3(inf, 0, 0.1), 0.0}, std::pair{Vector3(0.2, std::nan(""), 0.1), 0.0}}) {
    const IkResult ik = SolveIk(arm, target, pitch);
    EXPECT_FALSE(ik.reachable);
    EXPECT_TRUE(Contains(ik.reason, "not a finite number")) << ik.reason;
  }
}

TEST(SolveIkTest, TargetOnTheBaseAxisUsesTheGivenYaw) {
  const ArmModel arm = Al5dPreset();
  const Vector3 target(0, 0, 0.30);
  const IkResult ik = SolveIk(arm, target, kPi / 2);
  ASSERT_TRUE(ik.reachable) << ik.reason;
  EXPECT_NEAR(ik.solution->angles.base, 0, 0);
  EXPECT_TRUE(Contains(ik.note, "base axis")) << ik.note;
  ExpectReaches(arm, ik.solution->angles, target, kPi / 2, "on axis");
  // The wrist point is straight above the shoulder: that counts as in front, so elbow up
  // has the elbow behind the base axis, as just in front of it.
  EXPECT_EQ(ik.solution->branch, ElbowBranch::kUp);
  EXPECT_GT(ik.solution->angles.shoulder, kPi / 2);
  const IkResult in_front = SolveIk(arm, Vector3(1e-6, 0, 0.30), kPi / 2);
  ASSERT_TRUE(in_front.reachable);
  EXPECT_EQ(in_front.solution->branch, ElbowBranch::kUp);
  EXPECT_NEAR(in_front.solution->angles.shoulder, ik.solution->angles.shoulder, 1e-4);

  IkOptions options;
  options.base_on_axis = 0.5;
  const IkResult turned = SolveIk(arm, target, DegToRad(60), options);
  ASSERT_TRUE(turned.reachable) << turned.reason;
  EXPECT_NEAR(turned.solution->angles.base, 0.5, 1e-15);
  ExpectReaches(arm, turned.solution->angles, target, DegToRad(60), "on axis, turned", 0.5);

  const IkResult off_axis = SolveIk(arm, Vector3(0.05, 0, 0.3), kPi / 2);
  EXPECT_TRUE(off_axis.note.empty());
}

TEST(SolveIkTest, FullExtensionHasOneSolutionPerYaw) {
  const ArmModel arm = Al5dPreset();
  const double L = 0.1465 + 0.1865;
  const Vector3 target(L + 0.1, 0, 0);
  const IkResult ik = SolveIk(arm, target, 0);
  ASSERT_TRUE(ik.reachable) << ik.reason;
  EXPECT_EQ(ik.candidates.size(), 2u);  // normal and reach-back
  EXPECT_NEAR(ik.solution->angles.shoulder, 0, 1e-6);
  EXPECT_NEAR(ik.solution->angles.elbow, 0, 1e-6);
  ExpectReaches(arm, ik.solution->angles, target, 0, "stretched");
  // Straight up along the base axis too.
  const IkResult up = SolveIk(arm, Vector3(0, 0, L + 0.1), kPi / 2);
  ASSERT_TRUE(up.reachable) << up.reason;
  EXPECT_NEAR(up.solution->angles.shoulder, kPi / 2, 1e-6);

  const IkResult beyond = SolveIk(arm, Vector3(L + 0.1 + 1e-4, 0, 0), 0);
  EXPECT_FALSE(beyond.reachable);
  EXPECT_TRUE(Contains(beyond.reason, "0.1 mm beyond reach")) << beyond.reason;
}

// Poses sampled within the AL5D's limits are found again from their tool centre point and
// IkPitch, and the solution reaches the same point.
TEST(SolveIkTest, RecoversSampledPosesWithinLimits) {
  const ArmModel arm = Al5dPreset();
  std::mt19937 rng(42);
  auto uniform_deg = [&](Joint j) {
    const ServoMap& s = arm.servo(j);
    return DegToRad(std::uniform_real_distribution<double>(s.min_angle_deg, s.max_angle_deg)(rng));
  };
  int reach_back = 0;
  for (int k = 0; k < 5000; ++k) {
    const JointAngles q{uniform_deg(Joint::kBase), uniform_deg(Joint::kShoulder),
                        uniform_deg(Joint::kElbow), uniform_deg(Joint::kWrist)};
    const Vector3 target = ForwardKinematics(arm.geometry, q).tcp;
    const double pitch = IkPitch(arm.geometry, q);
    const IkResult ik = SolveIk(arm, target, pitch);
    ASSERT_TRUE(ik.reachable) << ik.reason;
    ExpectReaches(arm, ik.solution->angles, target, pitch, "sampled");
    reach_back += ik.solution->reach_back;
  }
  EXPECT_GT(reach_back, 100);
}

}  // namespace
}  // namespace tofarm::arm

#include "tofarm/calib/pose_design.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "tofarm/arm/kinematics.h"
#include "tofarm/control/joint_commander.h"

namespace tofarm::calib {
namespace {

using arm::Joint;
using arm::kNeutralPulseUs;

std::vector<double> Grid(double lo, double hi, int points) {
  std::vector<double> v;
  for (int i = 0; i < points; ++i) v.push_back(lo + (hi - lo) * i / (points - 1));
  return v;
}

std::array<bool, arm::kKinematicJointCount> Calibrated(const arm::ArmModel& nominal) {
  return {true, true, true, nominal.geometry.tool_target.has_value()};
}

// log det of a symmetric positive definite matrix; −∞ when it is not.
double LogDet(const Eigen::MatrixXd& m) {
  const Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd& L = llt.matrixL();
  double s = 0;
  for (Eigen::Index i = 0; i < L.rows(); ++i) s += 2 * std::log(L(i, i));
  return s;
}

struct Candidate {
  PlannedPose pose;
  int phase = 0;  // 0 base rotation, 1 shoulder, 2 elbow, 3 wrist
  Eigen::MatrixXd information;
};

}  // namespace

bool TargetsDistinct(const arm::ArmModel& nominal, const arm::PulseWidths& pulses) {
  const arm::ArmPoints points = arm::ForwardKinematics(nominal.geometry, arm::AnglesFromPulses(nominal, pulses));
  const int n = nominal.geometry.tool_target ? 4 : 3;
  const double d = nominal.geometry.target_diameter;
  std::vector<double> separations = {nominal.geometry.shoulder_elbow, nominal.geometry.elbow_wrist};
  if (nominal.geometry.tool_target) separations.push_back(*nominal.geometry.tool_target);
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const double distance =
          (*points.target(static_cast<arm::Target>(a)) - *points.target(static_cast<arm::Target>(b))).norm();
      if (distance < 2 * d) return false;
      if (b == a + 1) continue;  // neighbours: their separation is the geometry's
      for (const double s : separations) {
        if (std::abs(distance - s) < d) return false;
      }
    }
  }
  return true;
}

RefinementInformation PlanInformation(const arm::ArmModel& nominal, const std::vector<PlannedPose>& plan) {
  std::vector<TargetMeasurement> at;
  const int n = nominal.geometry.tool_target ? 4 : 3;
  for (const PlannedPose& p : plan) {
    if (p.role != PoseRole::kBase && p.role != PoseRole::kSweep) continue;
    for (int k = 0; k < n; ++k) at.push_back({p.pulses, static_cast<arm::Target>(k), common::Vector3::Zero()});
  }
  // The information about the arm's parameters does not depend on where the camera is (a
  // rotation of C turns the residuals, not their lengths): C = B is as good as any.
  return InformationOf(at, common::RigidTransform::Identity(), nominal, Calibrated(nominal));
}

std::vector<PlannedPose> DesignFitPoses(const arm::ArmModel& nominal, const ProcedureConfig& config,
                                        double base_centre_us, double facing_us) {
  config.Validate();
  const bool has_tool = nominal.geometry.tool_target.has_value();
  arm::PulseWidths centre = arm::NeutralPulses();
  centre[0] = base_centre_us;
  const double f = config.designed_others_fraction;
  const int grid = config.designed_grid_points;
  std::vector<Candidate> candidates;
  auto admit = [&](const PlannedPose& pose, int phase) {
    if (control::CheckApproach(nominal, pose.pulses, config.overshoot_us)) return;
    if (!TargetsDistinct(nominal, pose.pulses)) return;
    Candidate c{pose, phase, PlanInformation(nominal, {pose}).information};
    candidates.push_back(std::move(c));
  };
  // The base rotation: the base alone over the centre ± designed_base_half_span_us (or less
  // where the base servo's range leaves less room: ProcedureConfig::BaseRotationRange).
  const auto [lo, hi] = config.BaseRotationRange(nominal.servo(arm::Joint::kBase), base_centre_us);
  for (const double d : Grid(lo, hi, grid)) {
    PlannedPose p{PoseRole::kBase, Joint::kBase, centre};
    p.pulses[0] += d;
    if (config.TurnsTooFarFromFacing(nominal, p.pulses[0], facing_us)) continue;
    admit(p, 0);
  }
  // The sweeps: the swept joint over its span, the other positioning joints at the centre or
  // ± f of their spans, the wrist ± designed_wrist_fraction of its (the shoulder's sweep with
  // the wrist raised, as the paper plan).
  const std::array<double, 4> half = {0, config.shoulder_half_span_us, config.elbow_half_span_us,
                                      config.wrist_half_span_us};
  const int last = has_tool ? 3 : 2;
  // Joint o on one side (−1, 0, +1) by its fraction of its half span.
  auto excursion = [&](int o, double side) { return side * (o == 3 ? config.designed_wrist_fraction : f) * half[o]; };
  for (int j = 1; j <= last; ++j) {
    arm::PulseWidths base = centre;
    if (j == 1) base[3] += config.shoulder_sweep_wrist_us;
    std::vector<int> others;
    for (int o = 1; o <= last; ++o) {
      if (o != j) others.push_back(o);
    }
    const std::array<double, 3> sides = {0, -1, 1};
    for (const double s : Grid(-half[j], half[j], grid)) {
      for (const double a : sides) {
        for (const double b : sides) {
          PlannedPose p{PoseRole::kSweep, static_cast<Joint>(j), base};
          p.pulses[j] += s;
          p.pulses[others[0]] += excursion(others[0], a);
          if (others.size() > 1) {
            p.pulses[others[1]] += excursion(others[1], b);
          } else if (b != 0) {
            continue;
          }
          admit(p, j);
        }
      }
    }
  }
  const int phases = last + 1;
  std::vector<int> count(phases, 0);
  for (const Candidate& c : candidates) ++count[c.phase];
  for (int ph = 0; ph < phases; ++ph) {
    if (count[ph] < config.designed_min_poses) {
      throw std::invalid_argument(
          "designed calibration plan: only " + std::to_string(count[ph]) + " admissible candidates for the " +
          (ph == 0 ? std::string("base rotation") : std::string(arm::JointName(static_cast<Joint>(ph))) + " sweep") +
          ", at least designed_min_poses = " + std::to_string(config.designed_min_poses) +
          (ph == 0 && std::isfinite(facing_us)
               ? " are needed within " + std::to_string(static_cast<int>(config.designed_max_facing_deg)) +
                     "° of where the discs face the camera (base " + std::to_string(static_cast<int>(facing_us)) +
                     " µs): turn the arm on the table towards the camera (or move the camera), or calibrate "
                     "with --plan paper"
               : std::string(" are needed; widen the spans or the servo's limits")));
    }
  }

  // The paper plan's variances: the design stops once it is as good on every parameter.
  const std::vector<PlannedPose> paper = [&] {
    ProcedureConfig p = config;
    p.plan = PlanKind::kPaper;
    p.validation_poses = 0;
    return PlanCalibration(nominal, p, base_centre_us);
  }();
  const RefinementInformation paper_information = PlanInformation(nominal, paper);
  const Eigen::Index n = paper_information.information.rows();
  const Eigen::VectorXd paper_variance =
      paper_information.information.ldlt().solve(Eigen::MatrixXd::Identity(n, n)).diagonal();
  // The servo maps' gains and offsets are what the design is for: a link length's variance
  // goes with the number of poses alone (every pose measures each link's length once, along
  // the link, whatever the pose), so the lengths and X_CB are left out of the comparison.
  Eigen::ArrayXd weight = Eigen::ArrayXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string& name = paper_information.parameters[static_cast<std::size_t>(i)];
    const bool map = (name.ends_with("_gain") || name.ends_with("_offset")) && name != "target_offset";
    if (map) weight[i] = 1;
  }

  // A tiny ridge keeps log det finite while phases are still empty.
  Eigen::MatrixXd M = 1e-6 * Eigen::MatrixXd::Identity(n, n);
  std::vector<bool> taken(candidates.size(), false);
  std::vector<int> chosen_count(phases, 0);
  std::vector<std::size_t> chosen;
  auto take = [&](std::size_t i) {
    if (i == candidates.size()) return false;
    taken[i] = true;
    M += candidates[i].information;
    ++chosen_count[candidates[i].phase];
    chosen.push_back(i);
    return true;
  };
  auto pick = [&](bool only_short_phases) {
    double best = -std::numeric_limits<double>::infinity();
    std::size_t best_i = candidates.size();
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      if (taken[i]) continue;
      if (only_short_phases) {
        // A phase's first poses each at another pulse of its joint: its line needs the spread.
        const int phase = candidates[i].phase;
        if (chosen_count[phase] >= config.designed_min_poses) continue;
        const double pulse = candidates[i].pose.pulses[phase];
        bool repeated = false;
        for (const std::size_t c : chosen) {
          repeated = repeated || (candidates[c].phase == phase && candidates[c].pose.pulses[phase] == pulse);
        }
        if (repeated) continue;
      }
      const double value = LogDet(M + candidates[i].information);
      if (value > best) {
        best = value;
        best_i = i;
      }
    }
    return take(best_i);
  };
  auto short_phase = [&] {
    return std::any_of(chosen_count.begin(), chosen_count.end(),
                       [&](int c) { return c < config.designed_min_poses; });
  };
  while (short_phase() && pick(true)) {
  }
  // Then the candidate that lowers the largest variance ratio to the paper's most (ties: the
  // sum of the ratios), until none exceeds 1.
  auto worst_ratio = [&](const Eigen::MatrixXd& m, double* sum) {
    const Eigen::VectorXd variance = m.ldlt().solve(Eigen::MatrixXd::Identity(n, n)).diagonal();
    const Eigen::ArrayXd ratio = weight * variance.array() / paper_variance.array();
    if (sum) *sum = ratio.sum();
    return ratio.maxCoeff();
  };
  auto pick_minimax = [&] {
    double best = std::numeric_limits<double>::infinity(), best_sum = best;
    std::size_t best_i = candidates.size();
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      if (taken[i]) continue;
      double sum = 0;
      const double worst = worst_ratio(M + candidates[i].information, &sum);
      if (worst < best - 1e-12 || (worst <= best + 1e-12 && sum < best_sum)) {
        best = worst;
        best_sum = sum;
        best_i = i;
      }
    }
    return take(best_i);
  };
  while (static_cast<int>(chosen.size()) < config.designed_max_fit_poses && !(worst_ratio(M, nullptr) <= 1) &&
         pick_minimax()) {
  }

  std::sort(chosen.begin(), chosen.end(), [&](std::size_t a, std::size_t b) {
    if (candidates[a].phase != candidates[b].phase) return candidates[a].phase < candidates[b].phase;
    const int j = candidates[a].phase;
    const arm::PulseWidths& pa = candidates[a].pose.pulses;
    const arm::PulseWidths& pb = candidates[b].pose.pulses;
    if (pa[j] != pb[j]) return pa[j] < pb[j];
    return pa < pb;
  });
  // Within a phase, from its first pose (the lowest swept pulse) on to the nearest pose not
  // yet visited (the largest joint travel: what a move's time goes with), for short moves.
  std::vector<PlannedPose> out;
  auto travel = [](const arm::PulseWidths& a, const arm::PulseWidths& b) {
    double most = 0;
    for (int j = 0; j < arm::kJointCount; ++j) most = std::max(most, std::abs(a[j] - b[j]));
    return most;
  };
  for (std::size_t begin = 0; begin < chosen.size();) {
    std::size_t end = begin;
    while (end < chosen.size() && candidates[chosen[end]].phase == candidates[chosen[begin]].phase) ++end;
    for (std::size_t k = begin; k < end; ++k) {
      if (k > begin) {
        const arm::PulseWidths& here = candidates[chosen[k - 1]].pose.pulses;
        std::size_t nearest = k;
        for (std::size_t m = k + 1; m < end; ++m) {
          if (travel(here, candidates[chosen[m]].pose.pulses) < travel(here, candidates[chosen[nearest]].pose.pulses)) {
            nearest = m;
          }
        }
        std::swap(chosen[k], chosen[nearest]);
      }
      out.push_back(candidates[chosen[k]].pose);
    }
    begin = end;
  }
  return out;
}

}  // namespace tofarm::calib

// Inverse kinematics of tofarm::arm against orocos KDL on the same AL5D chain.
//
// 10,000 reachable targets are made by sampling joint angles uniformly within the al5d
// preset's joint limits (seeded) and running them through our forward kinematics; each target
// is the tool centre point and the gripper pitch (IkPitch). For each target:
//   - tofarm::arm::IkSolver::Solve (closed form, the paper's two circles, every limit checked;
//     SolveIk is the same through a solver built per call);
//   - KDL::ChainIkSolverPos_LMA from the nominal pose (all servos at 1500 µs), with weights
//     L = (1, 1, 1, w, w, 0): position, plus rotation about B's x and y, which carries the
//     gripper pitch; rotation about B's z (the yaw, fixed by the position) is not weighted.
// Success: our IK reports a solution within limits whose FK is within 1e-9 m of the target;
// KDL returns E_NOERROR with FK within 1e-6 m and the gripper pitch within 1e-6 rad.
// Our FK is also compared with KDL::ChainFkSolverPos_recursive at every sample (elbow, wrist,
// tool centre point).
//
// Run: build-*/bin/kinematics_bench --benchmark_repetitions=5
// (prints the Google Benchmark table, then a summary with the best of the repetitions)
#include <benchmark/benchmark.h>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "bench/best_runs.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/units.h"

namespace {

using tofarm::arm::ArmModel;
using tofarm::arm::JointAngles;
using tofarm::common::Vector3;

constexpr int kTargetCount = 10000;
constexpr unsigned kSeed = 20261213;
constexpr double kKdlRotationWeight = 0.1;  // m per rad
constexpr double kKdlEps = 1e-12;           // on the weighted error norm
constexpr int kKdlMaxIterations = 500;

struct Target {
  Vector3 p_BE;
  double pitch = 0;     // as SolveIk takes it
  JointAngles sampled;  // the pose it came from
};

const ArmModel& Arm() {
  static const ArmModel arm = tofarm::arm::Al5dPreset();
  return arm;
}

const std::vector<Target>& Targets() {
  static const std::vector<Target> targets = [] {
    std::mt19937_64 rng(kSeed);
    const ArmModel& arm = Arm();
    auto sample = [&](tofarm::arm::Joint j) {
      const auto& s = arm.servo(j);
      return tofarm::common::DegToRad(
          std::uniform_real_distribution<double>(s.min_angle_deg, s.max_angle_deg)(rng));
    };
    std::vector<Target> out;
    out.reserve(kTargetCount);
    for (int i = 0; i < kTargetCount; ++i) {
      Target t;
      t.sampled =
          JointAngles{sample(tofarm::arm::Joint::kBase), sample(tofarm::arm::Joint::kShoulder),
                      sample(tofarm::arm::Joint::kElbow), sample(tofarm::arm::Joint::kWrist)};
      t.p_BE = tofarm::arm::ForwardKinematics(arm.geometry, t.sampled).tcp;
      t.pitch = tofarm::arm::IkPitch(arm.geometry, t.sampled);
      out.push_back(t);
    }
    return out;
  }();
  return targets;
}

// The AL5D as a KDL chain in B: base yaw about z, then three joints about −y (positive
// raises the next link), each followed by its link along the local x axis.
KDL::Chain Al5dChain(const tofarm::arm::ArmGeometry& g) {
  KDL::Chain chain;
  const KDL::Vector minus_y(0, -1, 0);
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame::Identity()));
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Vector::Zero(), minus_y, KDL::Joint::RotAxis),
                                KDL::Frame(KDL::Vector(g.shoulder_elbow, 0, 0))));
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Vector::Zero(), minus_y, KDL::Joint::RotAxis),
                                KDL::Frame(KDL::Vector(g.elbow_wrist, 0, 0))));
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Vector::Zero(), minus_y, KDL::Joint::RotAxis),
                                KDL::Frame(KDL::Vector(g.wrist_tool, 0, 0))));
  return chain;
}

// The goal frame for KDL: the sampled pose's tool frame (x along the gripper).
KDL::Frame Goal(const Target& t) {
  const JointAngles& q = t.sampled;
  return KDL::Frame(
      KDL::Rotation::RotZ(q.base) * KDL::Rotation::Rot(KDL::Vector(0, -1, 0), q.pitch()),
      KDL::Vector(t.p_BE.x(), t.p_BE.y(), t.p_BE.z()));
}

Eigen::Matrix<double, 6, 1> KdlWeights() {
  Eigen::Matrix<double, 6, 1> L;
  L << 1, 1, 1, kKdlRotationWeight, kKdlRotationWeight, 0;
  return L;
}

KDL::JntArray NominalStart() {
  const JointAngles q = tofarm::arm::AnglesFromPulses(Arm(), {1500, 1500, 1500, 1500, 1500});
  KDL::JntArray a(4);
  a(0) = q.base;
  a(1) = q.shoulder;
  a(2) = q.elbow;
  a(3) = q.wrist;
  return a;
}

struct Accuracy {
  int ours_ok = 0, kdl_ok = 0, kdl_within_limits = 0;
  double ours_max_error = 0, kdl_max_error = 0;
  double fk_max_difference = 0;
};

// One untimed pass over every target: success rates, errors and the FK comparison.
const Accuracy& Check() {
  static const Accuracy acc = [] {
    Accuracy a;
    const ArmModel& arm = Arm();
    const KDL::Chain chain = Al5dChain(arm.geometry);
    KDL::ChainFkSolverPos_recursive fk(chain);
    KDL::ChainIkSolverPos_LMA lma(chain, KdlWeights(), kKdlEps, kKdlMaxIterations);
    const KDL::JntArray start = NominalStart();
    KDL::JntArray q(4), out(4);
    for (const Target& t : Targets()) {
      // FK against KDL at the elbow, wrist and tool centre point.
      q(0) = t.sampled.base;
      q(1) = t.sampled.shoulder;
      q(2) = t.sampled.elbow;
      q(3) = t.sampled.wrist;
      const tofarm::arm::ArmPoints ours = tofarm::arm::ForwardKinematics(arm.geometry, t.sampled);
      const Vector3* points[3] = {&ours.elbow, &ours.wrist, &ours.tcp};
      for (int seg = 2; seg <= 4; ++seg) {
        KDL::Frame f;
        fk.JntToCart(q, f, seg);
        const Vector3 p(f.p.x(), f.p.y(), f.p.z());
        a.fk_max_difference = std::max(a.fk_max_difference, (p - *points[seg - 2]).norm());
      }

      const tofarm::arm::IkResult ik = tofarm::arm::IkSolver(arm).Solve(t.p_BE, t.pitch);
      if (ik.reachable) {
        const double e =
            (tofarm::arm::ForwardKinematics(arm.geometry, ik.solution->angles).tcp - t.p_BE).norm();
        a.ours_max_error = std::max(a.ours_max_error, e);
        if (e < 1e-9) ++a.ours_ok;
      }

      const int rc = lma.CartToJnt(start, Goal(t), out);
      if (rc == KDL::SolverI::E_NOERROR) {
        const JointAngles k{out(0), out(1), out(2), out(3)};
        const double e = (tofarm::arm::ForwardKinematics(arm.geometry, k).tcp - t.p_BE).norm();
        const double pitch_error =
            std::abs(std::remainder(tofarm::arm::IkPitch(arm.geometry, k) - t.pitch, 2 * M_PI));
        a.kdl_max_error = std::max(a.kdl_max_error, e);
        if (e < 1e-6 && pitch_error < 1e-6) {
          ++a.kdl_ok;
          // Within the joint limits, modulo 2π?
          bool inside = true;
          const double angles[4] = {k.base, k.shoulder, k.elbow, k.wrist};
          for (int j = 0; j < 4; ++j) {
            const auto& s = arm.servos[j];
            const double lo = tofarm::common::DegToRad(s.min_angle_deg);
            const double hi = tofarm::common::DegToRad(s.max_angle_deg);
            const double mid = 0.5 * (lo + hi);
            const double w = mid + std::remainder(angles[j] - mid, 2 * M_PI);
            inside = inside && w >= lo - 1e-9 && w <= hi + 1e-9;
          }
          if (inside) ++a.kdl_within_limits;
        }
      }
    }
    return a;
  }();
  return acc;
}

void SetAccuracyCounters(benchmark::State& state, int ok) {
  state.counters["success_rate"] = static_cast<double>(ok) / kTargetCount;
  state.counters["targets"] = kTargetCount;
}

void BM_TofarmSolveIk(benchmark::State& state) {
  const ArmModel& arm = Arm();
  const std::vector<Target>& targets = Targets();
  std::size_t i = 0;
  for (auto _ : state) {
    const Target& t = targets[i];
    tofarm::arm::IkResult r = tofarm::arm::SolveIk(arm, t.p_BE, t.pitch);
    benchmark::DoNotOptimize(r);
    if (++i == targets.size()) i = 0;
  }
  SetAccuracyCounters(state, Check().ours_ok);
  state.counters["max_tcp_error_m"] = Check().ours_max_error;
}
BENCHMARK(BM_TofarmSolveIk);

// The same solve through an IkSolver built once for the arm (as KDL's solver below is built
// once for its chain): the arm's limits and tolerances are prepared outside the loop.
void BM_TofarmIkSolver(benchmark::State& state) {
  const tofarm::arm::IkSolver solver(Arm());
  const std::vector<Target>& targets = Targets();
  std::size_t i = 0;
  for (auto _ : state) {
    const Target& t = targets[i];
    tofarm::arm::IkResult r = solver.Solve(t.p_BE, t.pitch);
    benchmark::DoNotOptimize(r);
    if (++i == targets.size()) i = 0;
  }
  SetAccuracyCounters(state, Check().ours_ok);
}
BENCHMARK(BM_TofarmIkSolver);

void BM_KdlChainIkSolverPosLma(benchmark::State& state) {
  const KDL::Chain chain = Al5dChain(Arm().geometry);
  KDL::ChainIkSolverPos_LMA lma(chain, KdlWeights(), kKdlEps, kKdlMaxIterations);
  const std::vector<Target>& targets = Targets();
  std::vector<KDL::Frame> goals;
  goals.reserve(targets.size());
  for (const Target& t : targets) goals.push_back(Goal(t));
  const KDL::JntArray start = NominalStart();
  KDL::JntArray out(4);
  std::size_t i = 0;
  for (auto _ : state) {
    const int rc = lma.CartToJnt(start, goals[i], out);
    benchmark::DoNotOptimize(rc);
    benchmark::DoNotOptimize(out.data.data());
    if (++i == goals.size()) i = 0;
  }
  SetAccuracyCounters(state, Check().kdl_ok);
  state.counters["within_joint_limits"] =
      static_cast<double>(Check().kdl_within_limits) / kTargetCount;
  state.counters["max_tcp_error_m"] = Check().kdl_max_error;
}
BENCHMARK(BM_KdlChainIkSolverPosLma);

void BM_TofarmForwardKinematics(benchmark::State& state) {
  const ArmModel& arm = Arm();
  const std::vector<Target>& targets = Targets();
  std::size_t i = 0;
  for (auto _ : state) {
    tofarm::arm::ArmPoints p = tofarm::arm::ForwardKinematics(arm.geometry, targets[i].sampled);
    benchmark::DoNotOptimize(p);
    if (++i == targets.size()) i = 0;
  }
  state.counters["fk_max_diff_vs_kdl_m"] = Check().fk_max_difference;
}
BENCHMARK(BM_TofarmForwardKinematics);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Check();  // the untimed accuracy pass, before any timing
  tofarm::bench::BestRunReporter reporter(benchmark::ConsoleReporter::OO_Tabular);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  const Accuracy& a = Check();
  const auto ours = reporter.times("BM_TofarmSolveIk");
  const auto solver = reporter.times("BM_TofarmIkSolver");
  const auto kdl = reporter.times("BM_KdlChainIkSolverPosLma");
  const auto fk = reporter.times("BM_TofarmForwardKinematics");
  std::printf(
      "summary: %d random reachable targets (seed %u); per solve, CPU (wall) ns, best of the "
      "repetitions:\n"
      "  tofarm IkSolver::Solve       %9.1f (%9.1f) ns  success %6.2f%%\n"
      "  tofarm SolveIk (free fn)     %9.1f (%9.1f) ns  (prepares the arm's limits per call)\n"
      "  KDL ChainIkSolverPos_LMA     %9.1f (%9.1f) ns  success %6.2f%%, %.2f%% within the "
      "joint limits\n"
      "  KDL / tofarm time ratio      %9.1f (%9.1f)\n"
      "  tofarm ForwardKinematics     %9.1f (%9.1f) ns\n"
      "  FK max |p_tofarm - p_KDL|    %9.3g m (limit 1e-9 m: %s)\n"
      "  tofarm IK target 100 ns/solve (CPU, IkSolver): %s\n",
      kTargetCount, kSeed, solver.cpu_ns, solver.real_ns, 100.0 * a.ours_ok / kTargetCount,
      ours.cpu_ns, ours.real_ns, kdl.cpu_ns, kdl.real_ns, 100.0 * a.kdl_ok / kTargetCount,
      100.0 * a.kdl_within_limits / kTargetCount, kdl.cpu_ns / solver.cpu_ns,
      kdl.real_ns / solver.real_ns, fk.cpu_ns, fk.real_ns, a.fk_max_difference,
      a.fk_max_difference < 1e-9 ? "met" : "NOT met", solver.cpu_ns <= 100 ? "met" : "NOT met");
  return 0;
}

#include "tofarm/targets/identification.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace tofarm::targets {
namespace {

using common::Vector3;

// Target positions of a random arm pose: a chain of links in a random vertical plane.
std::vector<Vector3> ArmTargets(std::mt19937_64& rng, const TargetSeparations& sep) {
  std::uniform_real_distribution<double> uni(-1, 1);
  const double yaw = uni(rng) * 1.5;
  const Vector3 forward(std::cos(yaw), 0, std::sin(yaw));  // in C: x right, y down, z forward
  const Vector3 up(0, -1, 0);
  const Vector3 shoulder(uni(rng) * 0.1, 0.1 + uni(rng) * 0.05, 0.9 + uni(rng) * 0.05);
  double angle = 0.8 + 0.6 * uni(rng);
  auto dir = [&](double a) { return std::cos(a) * forward + std::sin(a) * up; };
  std::vector<Vector3> p{shoulder};
  p.push_back(p.back() + sep.shoulder_elbow * dir(angle));
  angle -= 1.2 + 0.5 * uni(rng);
  p.push_back(p.back() + sep.elbow_wrist * dir(angle));
  if (sep.wrist_tool) {
    angle += 0.5 * uni(rng);
    p.push_back(p.back() + *sep.wrist_tool * dir(angle));
  }
  return p;
}

TEST(IdentificationTest, EveryPermutationIsNamedCorrectly) {
  std::mt19937_64 rng(1);
  for (bool tool : {false, true}) {
    IdentificationConfig cfg;
    if (!tool) cfg.separations.wrist_tool.reset();
    for (int pose = 0; pose < 20; ++pose) {
      const std::vector<Vector3> truth = ArmTargets(rng, cfg.separations);
      std::vector<int> order(truth.size());
      std::iota(order.begin(), order.end(), 0);
      do {
        std::vector<Vector3> observed;
        for (int k : order) observed.push_back(truth[k]);
        const Identification id = IdentifyTargets(observed, cfg);
        if (!id.identified()) {
          // Random poses may hit the paper's failure case; then it must say so.
          EXPECT_EQ(id.status, Identification::Status::kAmbiguous) << id.reason;
          continue;
        }
        for (std::size_t obs = 0; obs < order.size(); ++obs) {
          ASSERT_TRUE(id.name_of_observation[obs].has_value());
          EXPECT_EQ(static_cast<int>(*id.name_of_observation[obs]), order[obs]);
          EXPECT_EQ(id.observation_of_name[order[obs]], static_cast<int>(obs));
        }
        EXPECT_LT(id.rms_separation_error, 1e-9);
      } while (std::next_permutation(order.begin(), order.end()));
    }
  }
}

TEST(IdentificationTest, NoisyTargetsWithReflectionsPickTheRightSubset) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> noise(0, 0.001);
  std::uniform_real_distribution<double> uni(-0.3, 0.3);
  IdentificationConfig cfg;
  int identified = 0;
  for (int pose = 0; pose < 30; ++pose) {
    const std::vector<Vector3> truth = ArmTargets(rng, cfg.separations);
    std::vector<Vector3> observed;
    for (const auto& p : truth) observed.push_back(p + Vector3(noise(rng), noise(rng), noise(rng)));
    // Two reflections somewhere in the scene, inserted first and in the middle.
    observed.insert(observed.begin(), Vector3(uni(rng), uni(rng), 1.0 + uni(rng)));
    observed.insert(observed.begin() + 3, Vector3(uni(rng), uni(rng), 1.0 + uni(rng)));
    const std::vector<int> truth_index = {1, 2, 4, 5};
    const Identification id = IdentifyTargets(observed, cfg);
    if (id.status != Identification::Status::kIdentified) continue;
    ++identified;
    for (int name = 0; name < 4; ++name) EXPECT_EQ(id.observation_of_name[name], truth_index[name]);
    EXPECT_FALSE(id.name_of_observation[0].has_value());
    EXPECT_FALSE(id.name_of_observation[3].has_value());
  }
  EXPECT_GE(identified, 25);
}

// The paper's failure case: the wrist as far from the shoulder as the upper arm is long.
std::vector<Vector3> AmbiguousConfiguration(const TargetSeparations& sep) {
  const double l1 = sep.shoulder_elbow, l2 = sep.elbow_wrist;
  const Vector3 s(0, 0, 0.9), e = s + Vector3(l1, 0, 0);
  const double a = (2 * l1 * l1 - l2 * l2) / (2 * l1);  // |W − S| = l1, |W − E| = l2
  const Vector3 w = s + Vector3(a, -std::sqrt(l1 * l1 - a * a), 0);
  return {s, e, w};
}

TEST(IdentificationTest, AmbiguousConfigurationIsReportedAndPredictionsResolveIt) {
  IdentificationConfig cfg;
  cfg.separations.wrist_tool.reset();
  const std::vector<Vector3> p = AmbiguousConfiguration(cfg.separations);
  ASSERT_NEAR((p[2] - p[0]).norm(), cfg.separations.shoulder_elbow, 1e-12);
  const Identification id = IdentifyTargets(p, cfg);
  EXPECT_EQ(id.status, Identification::Status::kAmbiguous);
  EXPECT_FALSE(id.reason.empty());
  for (const auto& n : id.name_of_observation) EXPECT_FALSE(n.has_value());
  // Predictions 20 mm off the truth decide.
  std::vector<Vector3> predicted;
  for (const auto& q : p) predicted.push_back(q + Vector3(0.012, -0.01, 0.012));
  const Identification resolved = IdentifyTargets(p, cfg, predicted);
  ASSERT_TRUE(resolved.identified()) << resolved.reason;
  EXPECT_EQ(resolved.observation_of_name, (std::vector<int>{0, 1, 2}));
  EXPECT_NEAR(resolved.rms_prediction_error, Vector3(0.012, -0.01, 0.012).norm(), 1e-12);
  // Predictions far from everything: no answer.
  for (auto& q : predicted) q += Vector3(0.3, 0, 0);
  EXPECT_EQ(IdentifyTargets(p, cfg, predicted).status, Identification::Status::kNotFound);
}

TEST(IdentificationTest, TooFewOrNonMatchingTargetsAreNotFound) {
  IdentificationConfig cfg;
  const Identification few = IdentifyTargets({Vector3(0, 0, 1), Vector3(0.1, 0, 1)}, cfg);
  EXPECT_EQ(few.status, Identification::Status::kNotFound);
  EXPECT_NE(few.reason.find("need 4"), std::string::npos);
  const Identification none = IdentifyTargets(
      {Vector3(0, 0, 1), Vector3(0.01, 0, 1), Vector3(0.02, 0, 1), Vector3(0.03, 0, 1)}, cfg);
  EXPECT_EQ(none.status, Identification::Status::kNotFound);
  EXPECT_THROW(IdentifyTargets({}, cfg, std::vector<Vector3>{Vector3::Zero()}),
               std::invalid_argument);
  cfg.tolerance = 0;
  EXPECT_THROW(IdentifyTargets({}, cfg), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::targets

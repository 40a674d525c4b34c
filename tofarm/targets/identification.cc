#include "tofarm/targets/identification.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace tofarm::targets {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f mm", metres * 1e3);
  return buf;
}

struct Candidate {
  std::array<int, arm::kTargetCount> obs{};
  double rms = 0;
  double prediction_rms = 0;
};

}  // namespace

void TargetSeparations::Validate() const {
  auto check = [](double v, const char* what) {
    if (!(std::isfinite(v) && v > 0)) {
      throw std::invalid_argument(std::string("target separations: ") + what + " " +
                                  std::to_string(v) + " m must be > 0");
    }
  };
  check(shoulder_elbow, "shoulder_elbow");
  check(elbow_wrist, "elbow_wrist");
  if (wrist_tool) check(*wrist_tool, "wrist_tool");
}

void IdentificationConfig::Validate() const {
  separations.Validate();
  auto check = [](double v, const char* what) {
    if (!(std::isfinite(v) && v > 0)) {
      throw std::invalid_argument(std::string("identification: ") + what + " " +
                                  std::to_string(v) + " m must be > 0");
    }
  };
  check(tolerance, "tolerance");
  check(ambiguity_margin, "ambiguity_margin");
  check(prediction_tolerance, "prediction_tolerance");
  check(prediction_margin, "prediction_margin");
  if (max_candidates < separations.target_count() || max_candidates > 16) {
    throw std::invalid_argument("identification: max_candidates " + std::to_string(max_candidates) +
                                " must be in [" + std::to_string(separations.target_count()) +
                                ", 16]");
  }
}

Identification IdentifyTargets(const std::vector<common::Vector3>& positions,
                               const IdentificationConfig& config,
                               const std::optional<std::vector<common::Vector3>>& predicted) {
  config.Validate();
  const int k = config.separations.target_count();
  if (predicted && static_cast<int>(predicted->size()) != k) {
    throw std::invalid_argument("identification: " + std::to_string(predicted->size()) +
                                " predicted positions given, expected " + std::to_string(k));
  }
  std::array<double, arm::kTargetCount - 1> link{config.separations.shoulder_elbow,
                                               config.separations.elbow_wrist,
                                               config.separations.wrist_tool.value_or(0.0)};
  Identification result;
  result.observation_of_name.assign(static_cast<std::size_t>(k), -1);
  result.name_of_observation.assign(positions.size(), std::nullopt);
  result.runner_up_rms_separation_error = kInf;
  result.rms_prediction_error = std::numeric_limits<double>::quiet_NaN();
  const int m = std::min(static_cast<int>(positions.size()), config.max_candidates);
  if (m < k) {
    result.status = Identification::Status::kNotFound;
    result.reason = "found " + std::to_string(positions.size()) + " target(s), need " +
                    std::to_string(k);
    return result;
  }

  // Depth-first over injective assignments name → observation, pruning any link whose
  // separation error exceeds the tolerance.
  std::vector<Candidate> candidates;
  Candidate current;
  std::array<bool, 16> used{};
  auto search = [&](auto&& self, int name, double sum_sq) -> void {
    if (name == k) {
      current.rms = std::sqrt(sum_sq / (k - 1));
      candidates.push_back(current);
      return;
    }
    for (int j = 0; j < m; ++j) {
      if (used[j]) continue;
      double add = 0;
      if (name > 0) {
        const double d = (positions[j] - positions[current.obs[name - 1]]).norm();
        const double e = d - link[name - 1];
        if (std::abs(e) > config.tolerance) continue;
        add = e * e;
      }
      used[j] = true;
      current.obs[name] = j;
      self(self, name + 1, sum_sq + add);
      used[j] = false;
    }
  };
  search(search, 0, 0.0);
  if (candidates.empty()) {
    result.status = Identification::Status::kNotFound;
    result.reason = "no assignment of " + std::to_string(m) +
                    " target(s) matches the separations within " + Mm(config.tolerance);
    return result;
  }

  auto accept = [&](const Candidate& c) {
    for (int name = 0; name < k; ++name) {
      result.observation_of_name[name] = c.obs[name];
      result.name_of_observation[c.obs[name]] = static_cast<Target>(name);
    }
    result.rms_separation_error = c.rms;
  };
  auto describe = [&](const Candidate& c) {
    std::string s;
    for (int name = 0; name < k; ++name) {
      if (name) s += ", ";
      s += std::string(arm::TargetName(static_cast<Target>(name))) + "=#" + std::to_string(c.obs[name]);
    }
    return s;
  };

  if (predicted) {
    for (Candidate& c : candidates) {
      double sq = 0;
      for (int name = 0; name < k; ++name) sq += (positions[c.obs[name]] - (*predicted)[name]).squaredNorm();
      c.prediction_rms = std::sqrt(sq / k);
    }
    std::sort(candidates.begin(), candidates.end(),
              [](const Candidate& a, const Candidate& b) { return a.prediction_rms < b.prediction_rms; });
    const Candidate& best = candidates[0];
    result.rms_prediction_error = best.prediction_rms;
    if (candidates.size() > 1) result.runner_up_rms_separation_error = candidates[1].rms;
    if (best.prediction_rms > config.prediction_tolerance) {
      result.status = Identification::Status::kNotFound;
      result.reason = "the best assignment by separations (" + describe(best) + ") is " +
                      Mm(best.prediction_rms) + " RMS from the predicted positions (tolerance " +
                      Mm(config.prediction_tolerance) + ")";
      return result;
    }
    if (candidates.size() > 1 &&
        candidates[1].prediction_rms - best.prediction_rms < config.prediction_margin) {
      result.status = Identification::Status::kAmbiguous;
      result.reason = "assignments " + describe(best) + " and " + describe(candidates[1]) +
                      " are both within " + Mm(config.prediction_margin) +
                      " of each other's distance to the predictions";
      return result;
    }
    accept(best);
    result.status = Identification::Status::kIdentified;
    return result;
  }

  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.rms < b.rms; });
  const Candidate& best = candidates[0];
  result.rms_separation_error = best.rms;
  if (candidates.size() > 1) {
    result.runner_up_rms_separation_error = candidates[1].rms;
    if (candidates[1].rms - best.rms < config.ambiguity_margin) {
      result.status = Identification::Status::kAmbiguous;
      result.reason = "assignments " + describe(best) + " (" + Mm(best.rms) + " RMS) and " +
                      describe(candidates[1]) + " (" + Mm(candidates[1].rms) +
                      " RMS) fit the separations about equally; give predicted positions";
      return result;
    }
  }
  accept(best);
  result.status = Identification::Status::kIdentified;
  return result;
}

}  // namespace tofarm::targets

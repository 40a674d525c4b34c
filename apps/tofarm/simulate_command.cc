// tofarm simulate: render the simulated rig (docs/scene.md) and write its raw captures, the
// processed frame and the ground truth.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "apps/tofarm/commands.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/common/file_io.h"
#include "tofarm/common/json.h"
#include "tofarm/common/units.h"
#include "tofarm/common/yaml.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/tof/amcw.h"
#include "tofarm/tof/frame_averager.h"
#include "tofarm/tof/frame_images.h"
#include "tofarm/tof/point_cloud_file.h"
#include "tofarm/tof/raw_captures_file.h"

namespace tofarm::apps {
namespace {

struct SimulateFlags {
  std::string scene_file;
  std::string pose;
  int frames = 1;
  bool average = false;
  std::optional<std::uint64_t> seed;
  std::string out_dir = "tofarm_simulate";
  std::string mjcf_file;
  bool print_default_scene = false;
  bool json = false;
};

void EmitPointMm(YAML::Emitter& out, const common::Vector3& p) {
  out << YAML::Flow << YAML::BeginSeq << p.x() * 1e3 << p.y() * 1e3 << p.z() * 1e3 << YAML::EndSeq;
}

std::string TruthYaml(const sim::Simulation& s_const, const sim::SimTruth& t,
                      const arm::PulseWidths& pulses, int frames, bool average) {
  const sim::Scene& scene = s_const.scene();
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::Comment("tofarm simulate: ground truth (docs/scene.md)");
  out << YAML::BeginMap;
  out << YAML::Key << "seed" << YAML::Value << scene.seed;
  out << YAML::Key << "time_s" << YAML::Value << t.time_s;
  out << YAML::Key << "frames" << YAML::Value << frames;
  out << YAML::Key << "averaged" << YAML::Value << average;
  out << YAML::Key << "X_WC" << YAML::Value;
  common::EmitTransform(out, t.X_WC);
  out << YAML::Key << "X_WB" << YAML::Value;
  common::EmitTransform(out, t.X_WB);
  out << YAML::Key << "X_CB" << YAML::Value;
  common::EmitTransform(out, t.X_CB());
  if (t.has_arm) {
    out << YAML::Key << "pulses_us" << YAML::Value << YAML::BeginMap;
    for (const arm::Joint j : arm::kAllJoints) {
      out << YAML::Key << std::string(arm::JointName(j)) << YAML::Value
          << pulses[static_cast<int>(j)];
    }
    out << YAML::EndMap;
    out << YAML::Key << "joints_deg" << YAML::Value << YAML::BeginMap;
    const double deg[] = {t.joints.base, t.joints.shoulder, t.joints.elbow, t.joints.wrist,
                          t.gripper_angle};
    for (const arm::Joint j : arm::kAllJoints) {
      out << YAML::Key << std::string(arm::JointName(j)) << YAML::Value
          << common::RadToDeg(deg[static_cast<int>(j)]);
    }
    out << YAML::EndMap;
    out << YAML::Key << "targets_C_mm" << YAML::Value << YAML::BeginMap;
    for (const sim::TargetPoint& p : t.targets_C) {
      out << YAML::Key << std::string(arm::TargetName(p.target)) << YAML::Value;
      EmitPointMm(out, p.p_C);
    }
    out << YAML::EndMap;
    if (t.tcp_C) {
      out << YAML::Key << "tcp_C_mm" << YAML::Value;
      EmitPointMm(out, *t.tcp_C);
    }
    out << YAML::Key << "gripper_opening_mm" << YAML::Value << t.gripper_opening * 1e3;
  } else {
    out << YAML::Key << "arm" << YAML::Value << YAML::Null;
  }
  // The dynamic objects where the physics has put them.
  bool any_dynamic = false;
  for (const sim::SimTruth::Object& o : t.objects) any_dynamic |= o.state.dynamic;
  if (any_dynamic) {
    out << YAML::Key << "objects" << YAML::Value << YAML::BeginMap;
    for (const sim::SimTruth::Object& o : t.objects) {
      if (!o.state.dynamic) continue;
      out << YAML::Key << o.state.name << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "position_W_mm" << YAML::Value;
      EmitPointMm(out, o.state.X_WO.translation());
      out << YAML::Key << "position_C_mm" << YAML::Value;
      EmitPointMm(out, o.X_CO.translation());
      out << YAML::Key << "held" << YAML::Value << o.held();
      out << YAML::EndMap;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

/// The names simulate writes in its output folder.
constexpr const char* kSetNames[] = {"c0.png",    "c1.png",    "c2.png",    "c3.png",
                                     "amplitude.png", "range.png", "cloud.ply", "cloud.pcd",
                                     "truth.yaml"};

/// Refuses an MJCF path that is one of the output set's files (it would replace, say, c0.png
/// with XML; issue #15, 15).
void RefuseMjcfInTheSet(const std::filesystem::path& mjcf, const std::filesystem::path& dir) {
  std::error_code ec;
  const auto mjcf_abs = std::filesystem::weakly_canonical(mjcf, ec);
  for (const char* name : kSetNames) {
    const auto file_abs = std::filesystem::weakly_canonical(dir / name, ec);
    if (!ec && file_abs == mjcf_abs) {
      throw CLI::ValidationError("--write-mjcf", mjcf.string() + " is the output set's " + name +
                                 " (--out " + dir.string() + "); give another file");
    }
  }
}

void Run(const SimulateFlags& flags, int& exit_code) {
  if (flags.print_default_scene) {
    std::cout << sim::DefaultSceneYaml();
    exit_code = kExitOk;
    return;
  }
  const std::filesystem::path dir(flags.out_dir);
  if (!flags.mjcf_file.empty()) RefuseMjcfInTheSet(flags.mjcf_file, dir);
  sim::Scene scene =
      flags.scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(flags.scene_file);
  if (flags.seed) scene.seed = *flags.seed;

  arm::PulseWidths pulses = scene.arm.initial_pulses_us;
  if (!flags.pose.empty()) {
    if (!scene.arm.present) {
      throw std::invalid_argument("simulate: --pose: the scene has no arm");
    }
    try {
      pulses = arm::ParsePulseAssignments(flags.pose, pulses);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("simulate: --pose: ") + e.what());
    }
    // Out-of-range pulses are rejected, never clamped.
    for (const arm::Joint j : arm::kAllJoints) {
      const arm::ServoMap& m = scene.arm.model.servo(j);
      const double p = pulses[static_cast<int>(j)];
      const std::string name(arm::JointName(j));
      if (p < m.min_us || p > m.max_us) {
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "simulate: --pose: %s pulse %g µs is outside the servo's [%g, %g] µs",
                      name.c_str(), p, m.min_us, m.max_us);
        throw std::invalid_argument(buf);
      }
      const double a = m.AngleDeg(p);
      if (a < m.min_angle_deg || a > m.max_angle_deg) {
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "simulate: --pose: %s pulse %g µs gives %g°, outside the joint's "
                      "[%g, %g]°",
                      name.c_str(), p, a, m.min_angle_deg, m.max_angle_deg);
        throw std::invalid_argument(buf);
      }
    }
    scene.arm.initial_pulses_us = pulses;
  }

  sim::Simulation sim(scene);
  sim::SimTruth truth = sim.Truth();
  // The first frame's raw captures (written as c0..c3.png) and its processing, then the rest.
  sim::SimCamera& camera = sim.camera();
  const double t0 = sim.clock().now();
  const tof::RawCaptures raw = camera.CaptureRaw();
  tof::Frame first = tof::Demodulate(raw, camera.model());
  first.timestamp_s = t0;
  // The frames are averaged as they come, not kept (10,000 frames would hold gigabytes).
  tof::FrameAverager averager(static_cast<std::size_t>(first.pixel_count()));
  averager.Add(first);
  const int progress_every = flags.frames >= 1000 ? flags.frames / 10 : 0;
  for (int k = 1; k < flags.frames; ++k) {
    averager.Add(camera.Capture());
    if (progress_every > 0 && (k + 1) % progress_every == 0) {
      std::fprintf(stderr, "simulate: %d of %d frames\n", k + 1, flags.frames);
    }
  }
  const tof::Frame stats = flags.frames > 1 ? averager.Result(first.width, first.height) : first;
  const tof::Frame& processed = flags.average ? stats : first;

  // Encode everything before writing anything.
  std::vector<common::NamedFile> files = tof::EncodeRawCaptures(raw);
  files.emplace_back("amplitude.png", tof::EncodeAmplitudePng(processed));
  files.emplace_back("range.png", tof::EncodeRangePng(processed));
  files.emplace_back("cloud.ply", tof::EncodePly(processed));
  files.emplace_back("cloud.pcd", tof::EncodePcd(processed));
  files.emplace_back("truth.yaml", TruthYaml(sim, truth, pulses, flags.frames, flags.average));

  common::WriteFileSet(dir, files);
  if (!flags.mjcf_file.empty()) common::WriteFileAtomically(flags.mjcf_file, sim.world().mjcf());

  // Summary.
  int valid = 0, saturated = 0;
  for (int i = 0; i < processed.pixel_count(); ++i) {
    if (processed.valid(i)) ++valid;
    if (processed.flags[static_cast<std::size_t>(i)] & tof::kPixelSaturated) ++saturated;
  }
  std::optional<double> median_sigma_mm;
  if (flags.frames > 1 && !stats.distance_std.empty()) {
    std::vector<float> sd;
    for (const float s : stats.distance_std) {
      if (std::isfinite(s)) sd.push_back(s);
    }
    if (!sd.empty()) {
      std::nth_element(sd.begin(), sd.begin() + static_cast<long>(sd.size() / 2), sd.end());
      median_sigma_mm = sd[sd.size() / 2] * 1e3;
    }
  }
  if (flags.json) {
    common::Json targets = common::Json::MakeObject();
    for (const sim::TargetPoint& p : truth.targets_C) {
      targets.Set(std::string(arm::TargetName(p.target)),
                  common::Json(common::Json::Array{p.p_C.x() * 1e3, p.p_C.y() * 1e3, p.p_C.z() * 1e3}));
    }
    common::Json files_written = common::Json::MakeArray();
    for (const auto& [name, bytes] : files) files_written.Push(common::Json(name));
    std::cout << common::Json::MakeObject()
                     .Set("frames", flags.frames)
                     .Set("averaged", flags.average)
                     .Set("width", processed.width)
                     .Set("height", processed.height)
                     .Set("seed", static_cast<double>(scene.seed))
                     .Set("integration_time_ms", scene.camera.sensor.integration_time_ms)
                     .Set("pixels", processed.pixel_count())
                     .Set("valid", valid)
                     .Set("saturated", saturated)
                     .Set("median_range_sigma_mm", common::Json(median_sigma_mm))
                     .Set("targets_C_mm", std::move(targets))
                     .Set("out", dir.string())
                     .Set("files", std::move(files_written))
                     .Set("mjcf", flags.mjcf_file.empty() ? common::Json() : common::Json(flags.mjcf_file))
                     .Dump(2)
              << "\n";
    exit_code = kExitOk;
    return;
  }
  std::printf("simulated %d frame%s (%s) of %dx%d px, seed %llu, integration %.3g ms\n",
              flags.frames, flags.frames == 1 ? "" : "s",
              flags.average ? "averaged" : "first written", processed.width, processed.height,
              static_cast<unsigned long long>(scene.seed), scene.camera.sensor.integration_time_ms);
  std::printf("valid pixels %d of %d, saturated %d\n", valid, processed.pixel_count(), saturated);
  if (median_sigma_mm) {
    std::printf("median per-pixel range sigma over %d frames: %.2f mm\n", flags.frames,
                *median_sigma_mm);
  }
  for (const sim::TargetPoint& p : truth.targets_C) {
    std::printf("target %-8s in C: %9.2f %9.2f %9.2f mm\n", std::string(arm::TargetName(p.target)).c_str(), p.p_C.x() * 1e3,
                p.p_C.y() * 1e3, p.p_C.z() * 1e3);
  }
  std::printf("wrote %s/{c0..c3,amplitude,range}.png, cloud.ply, cloud.pcd, truth.yaml\n",
              dir.string().c_str());
  if (!flags.mjcf_file.empty()) std::printf("wrote MJCF %s\n", flags.mjcf_file.c_str());
  exit_code = kExitOk;
}

}  // namespace

void AddSimulateCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<SimulateFlags>();
  auto seed = std::make_shared<long long>(-1);
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Render the simulated rig (the embedded default scene: the paper's set-up) and write "
      "c0..c3.png, amplitude.png, range.png, cloud.ply, cloud.pcd and truth.yaml");
  cmd->add_option("--scene", flags->scene_file, "Scene YAML file (docs/scene.md)");
  cmd->add_option("--pose", flags->pose,
                  "Pulse widths, e.g. base=1500,shoulder=1400,elbow=1600,wrist=1500,gripper=1500 "
                  "(joints not named keep the scene's initial_us)");
  cmd->add_option("--frames", flags->frames, "Frames to capture")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_flag("--average", flags->average, "Write the average of the frames");
  cmd->add_option("--seed", *seed, "Random seed (overrides the scene's seed)");
  cmd->add_option("--out", flags->out_dir, "Output folder")->capture_default_str();
  cmd->add_option("--write-mjcf", flags->mjcf_file,
                  "Also write the scene as MJCF for MuJoCo's viewer");
  cmd->add_flag("--print-default-scene", flags->print_default_scene,
                "Print the embedded default scene's YAML and exit");
  cmd->add_flag("--json", flags->json, "Print the summary as JSON (keys in docs/formats.md)");
  cmd->callback([flags, seed, &exit_code]() {
    if (*seed >= 0) flags->seed = static_cast<std::uint64_t>(*seed);
    Run(*flags, exit_code);
  });
}

}  // namespace tofarm::apps

// tofarm inspect: statistics, images and point clouds of SR4000 frames or raw captures.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/tofarm/commands.h"
#include "tofarm/common/file_io.h"
#include "tofarm/common/json.h"
#include "tofarm/common/number_format.h"
#include "tofarm/tof/amcw.h"
#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"
#include "tofarm/tof/frame_images.h"
#include "tofarm/tof/point_cloud_file.h"
#include "tofarm/tof/raw_captures_file.h"
#include "tofarm/tof/sr4000_file.h"

namespace tofarm::apps {
namespace {

using common::Json;
namespace fs = std::filesystem;

struct InspectFlags {
  std::vector<std::string> files;
  std::vector<std::string> raw;
  bool average = false;
  std::string camera = "sr4000";
  std::optional<double> modulation_frequency_hz;
  std::string out;
  bool json = false;
};

/// What is known about one inspected frame.
struct Inspected {
  std::vector<std::string> files;
  std::string source;  // "dat" or "raw"
  tof::Frame frame;
  int frames = 1;  // frames averaged
};

std::optional<double> Median(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(mid), v.end());
  const double hi = v[mid];
  if (v.size() % 2 == 1) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<long>(mid));
  return 0.5 * (lo + hi);
}

struct Stats {
  std::optional<double> min, mean, median, max;
};

Stats Summarise(const std::vector<double>& v) {
  Stats s;
  if (v.empty()) return s;
  double sum = 0;
  s.min = s.max = v[0];
  for (double x : v) {
    sum += x;
    s.min = std::min(*s.min, x);
    s.max = std::max(*s.max, x);
  }
  s.mean = sum / static_cast<double>(v.size());
  s.median = Median(v);
  return s;
}

Json StatsJson(const Stats& s, bool with_mean) {
  Json j = Json::MakeObject();
  j.Set("min", Json(s.min));
  if (with_mean) j.Set("mean", Json(s.mean));
  j.Set("median", Json(s.median));
  j.Set("max", Json(s.max));
  return j;
}

std::string Fixed(const std::optional<double>& v, int decimals) {
  return v ? common::FormatFixed(*v, decimals) : "n/a";
}

/// The statistics of one frame as JSON (keys in docs/formats.md) and as text.
Json Describe(const Inspected& in, std::string* text) {
  const tof::Frame& f = in.frame;
  int valid = 0, nan = 0, saturated = 0, low = 0;
  std::vector<double> range, amplitude, dist_std;
  for (int i = 0; i < f.pixel_count(); ++i) {
    const bool ok = f.valid(i) && std::isfinite(f.distance[i]);
    valid += f.valid(i);
    nan += std::isnan(f.distance[i]);
    saturated += (f.flags[i] & tof::kPixelSaturated) != 0;
    low += (f.flags[i] & tof::kPixelLowAmplitude) != 0;
    if (ok) range.push_back(f.distance[i]);
    if (std::isfinite(f.amplitude[i])) amplitude.push_back(f.amplitude[i]);
    if (f.averaged() && ok && std::isfinite(f.distance_std[i]))
      dist_std.push_back(f.distance_std[i]);
  }
  const Stats r = Summarise(range), a = Summarise(amplitude);
  Json j = Json::MakeObject();
  Json files = Json::MakeArray();
  for (const auto& name : in.files) files.Push(Json(name));
  j.Set("files", std::move(files));
  j.Set("source", Json(in.source));
  j.Set("frames", Json(in.frames));
  j.Set("width", Json(f.width));
  j.Set("height", Json(f.height));
  j.Set("pixels", Json(f.pixel_count()));
  j.Set("valid", Json(valid));
  j.Set("nan", Json(nan));
  j.Set("saturated", Json(saturated));
  j.Set("low_amplitude", Json(low));
  j.Set("range_m", StatsJson(r, false));
  j.Set("amplitude", StatsJson(a, true));
  if (f.averaged()) j.Set("distance_std_median_m", Json(Median(dist_std)));
  j.Set("timestamp_s", Json(f.timestamp_s));

  std::string& t = *text;
  if (in.source == "raw") {
    t += "raw captures " + in.files[0] + " " + in.files[1] + " " + in.files[2] + " " + in.files[3];
  } else if (in.files.size() == 1) {
    t += in.files[0];
  } else {
    t += "average of " + std::to_string(in.frames) + " frames: " + in.files[0] + " …";
  }
  t += "\n";
  t += "  resolution     " + std::to_string(f.width) + " x " + std::to_string(f.height) + " (" +
       std::to_string(f.pixel_count()) + " pixels)\n";
  t += "  pixels         valid " + std::to_string(valid) + ", NaN " + std::to_string(nan) +
       ", saturated " + std::to_string(saturated) + ", low amplitude " + std::to_string(low) + "\n";
  t += "  range (m)      min " + Fixed(r.min, 4) + ", median " + Fixed(r.median, 4) + ", max " +
       Fixed(r.max, 4) + "\n";
  t += "  amplitude      min " + Fixed(a.min, 1) + ", mean " + Fixed(a.mean, 1) + ", median " +
       Fixed(a.median, 1) + ", max " + Fixed(a.max, 1) + "\n";
  if (f.averaged()) {
    t += "  frames         " + std::to_string(in.frames) + " averaged, median distance std " +
         Fixed(Median(dist_std), 4) + " m\n";
  }
  return j;
}

/// Encodes every output first, then writes them as one set (the folder holds one run or none).
void WriteOutputs(const tof::Frame& frame, const fs::path& dir) {
  common::WriteFileSet(dir, {
                                {"amplitude.png", tof::EncodeAmplitudePng(frame)},
                                {"range.png", tof::EncodeRangePng(frame)},
                                {"cloud.ply", tof::EncodePly(frame)},
                                {"cloud.pcd", tof::EncodePcd(frame)},
                            });
}

void Run(const InspectFlags& flags, bool camera_given, int& exit_code) {
  const bool raw = !flags.raw.empty();
  if (raw == !flags.files.empty()) {
    throw CLI::ValidationError("inspect", "give either FRAME.dat files or --raw C0 C1 C2 C3");
  }
  if (!raw && (camera_given || flags.modulation_frequency_hz)) {
    throw CLI::ValidationError("inspect",
                               "--camera and --modulation-frequency-hz apply to --raw only");
  }
  if (raw && flags.average)
    throw CLI::ValidationError("inspect", "--average applies to .dat files only");
  if (!raw && flags.files.size() > 1 && !flags.average && !flags.out.empty()) {
    throw CLI::ValidationError("inspect",
                               "--out writes one frame: give one .dat file, or --average");
  }

  std::vector<Inspected> results;
  if (raw) {
    tof::CameraConfig cfg = tof::CameraConfigFromArgument(flags.camera);
    if (flags.modulation_frequency_hz) cfg.modulation_frequency_hz = *flags.modulation_frequency_hz;
    const tof::CameraModel camera(cfg);
    const tof::RawCaptures captures =
        tof::ReadRawCaptures({flags.raw[0], flags.raw[1], flags.raw[2], flags.raw[3]});
    if (captures.width != camera.width() || captures.height != camera.height()) {
      throw std::runtime_error(flags.raw[0] + ": captures are " + std::to_string(captures.width) +
                               "x" + std::to_string(captures.height) + " but camera '" + cfg.name +
                               "' is " + std::to_string(camera.width()) + "x" +
                               std::to_string(camera.height()));
    }
    results.push_back({flags.raw, "raw", tof::Demodulate(captures, camera), 1});
  } else {
    std::vector<tof::Frame> frames;
    for (const auto& file : flags.files) frames.push_back(tof::ReadSr4000File(file));
    if (flags.average) {
      results.push_back(
          {flags.files, "dat", tof::AverageFrames(frames), static_cast<int>(frames.size())});
    } else {
      for (std::size_t k = 0; k < frames.size(); ++k) {
        results.push_back({{flags.files[k]}, "dat", std::move(frames[k]), 1});
      }
    }
  }

  std::string text;
  std::vector<Json> described;
  for (const auto& r : results) described.push_back(Describe(r, &text));
  if (!flags.out.empty()) WriteOutputs(results[0].frame, flags.out);
  if (flags.json) {
    const Json out = described.size() == 1 ? described[0] : Json(Json::Array(described));
    std::cout << out.Dump(2) << "\n";
  } else {
    std::cout << text;
    if (!flags.out.empty()) {
      std::cout << "wrote amplitude.png, range.png, cloud.ply, cloud.pcd in " << flags.out << "\n";
    }
  }
  exit_code = kExitOk;
}

}  // namespace

void AddInspectCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<InspectFlags>();
  CLI::App* cmd = app.add_subcommand(
      "inspect",
      "Statistics, images and point clouds of SR4000 .dat frames or of four raw captures");
  cmd->add_option("files", flags->files, "SwissRangerViewer .dat frames");
  cmd->add_option("--raw", flags->raw, "Four 16-bit greyscale PNG captures C0 C1 C2 C3")
      ->expected(4);
  cmd->add_flag("--average", flags->average, "Average the .dat frames (NaN samples ignored)");
  CLI::Option* camera =
      cmd->add_option("--camera", flags->camera, "Camera for --raw: sr4000 or a camera YAML file");
  cmd->add_option("--modulation-frequency-hz", flags->modulation_frequency_hz,
                  "Modulation frequency for --raw, Hz (overrides the camera's)");
  cmd->add_option("--out", flags->out,
                  "Folder for amplitude.png, range.png, cloud.ply, cloud.pcd (created)");
  cmd->add_flag("--json", flags->json, "Print one JSON object (an array for several frames)");
  cmd->callback([flags, camera, &exit_code] { Run(*flags, camera->count() > 0, exit_code); });
}

}  // namespace tofarm::apps

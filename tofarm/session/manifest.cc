#include "tofarm/session/manifest.h"

#include <stdexcept>
#include <system_error>

#include "tofarm/common/json.h"
#include "tofarm/common/yaml.h"

namespace tofarm::session {

std::optional<bool> Manifest::NotedFlag(const std::string& key) const {
  const std::optional<std::string> text = Noted(key);
  if (!text) return std::nullopt;
  if (*text != "true" && *text != "false") {
    throw std::invalid_argument("invocation." + key + ": '" + *text + "' is not true or false");
  }
  return *text == "true";
}

namespace {

using common::Json;
using common::YamlNode;

Json CommandJson(const RecordedCommand& c) {
  Json out = Json::MakeObject()
                 .Set("kind", c.kind == RecordedCommand::Kind::kMove ? "move" : "stop")
                 .Set("t_s", c.t_s)
                 .Set("after_capture", c.after_capture)
                 .Set("channels", Json::Numbers(c.channels.begin(), c.channels.end()));
  if (c.kind == RecordedCommand::Kind::kMove) {
    out.Set("move_time_s", c.move_time_s).Set("pulse_us", Json::Numbers(c.pulse_us.begin(), c.pulse_us.end()));
  }
  return out;
}

Json CaptureJson(const RecordedCapture& c) {
  Json images = Json::MakeArray();
  for (const std::string& name : c.images) images.Push(name);
  return Json::MakeObject()
      .Set("index", c.index)
      .Set("folder", c.folder)
      .Set("frames", c.frames)
      .Set("width_px", c.width)
      .Set("height_px", c.height)
      .Set("timestamp_s", c.timestamp_s)
      .Set("t_s", c.t_s)
      .Set("time", c.time)
      .Set("images", images);
}

std::vector<int> Channels(const YamlNode& node) {
  std::vector<int> out;
  for (const double c : node.Numbers("channels", {}, {0, 31})) {
    if (c != static_cast<int>(c)) node.Fail("channels", "expected whole channel numbers");
    out.push_back(static_cast<int>(c));
  }
  return out;
}

RecordedCommand ReadCommand(const YamlNode& node) {
  RecordedCommand c;
  const std::string kind = node.RequiredString("kind", {"move", "stop"});
  c.kind = kind == "move" ? RecordedCommand::Kind::kMove : RecordedCommand::Kind::kStop;
  c.t_s = node.RequiredNumber("t_s");
  c.after_capture = node.Integer("after_capture", 0, {0, 1e9});
  c.channels = Channels(node);
  if (c.kind == RecordedCommand::Kind::kMove) {
    c.move_time_s = node.RequiredNumber("move_time_s", common::kNonNegative);
    c.pulse_us = node.Numbers("pulse_us", {}, {0, 3000});
    if (c.pulse_us.size() != c.channels.size()) {
      node.Fail("pulse_us", "expected one pulse width per channel (" + std::to_string(c.channels.size()) + ")");
    }
  }
  return c;
}

RecordedCapture ReadCapture(const YamlNode& node) {
  RecordedCapture c;
  c.index = node.Integer("index", 0, {1, 1e9});
  c.folder = node.RequiredString("folder");
  c.frames = node.Integer("frames", 0, {1, 1e6});
  c.width = node.Integer("width_px", 0, {1, 8192});
  c.height = node.Integer("height_px", 0, {1, 8192});
  c.timestamp_s = node.RequiredNumber("timestamp_s");
  c.t_s = node.Number("t_s", 0);
  c.time = node.String("time", "");
  for (const YamlNode& image : node.List("images")) {
    if (!image.raw().IsScalar()) node.Fail("images", "expected image names");
    c.images.push_back(image.raw().Scalar());
  }
  // A capture folder is a relative path below the session folder, never outside it.
  const std::filesystem::path folder(c.folder);
  if (folder.is_absolute() || c.folder.find("..") != std::string::npos) {
    node.Fail("folder", "'" + c.folder + "' is not a folder inside the session");
  }
  return c;
}

}  // namespace

std::string ManifestJson(const Manifest& m) {
  Json settings = Json::MakeObject();
  for (const auto& [key, value] : m.camera_settings) settings.Set(key, value);
  Json invocation = Json::MakeObject();
  for (const auto& [key, value] : m.invocation) invocation.Set(key, value);
  Json runs = Json::MakeArray();
  for (const RecordedRun& r : m.runs) {
    runs.Push(Json::MakeObject().Set("started", r.started).Set("captures_at_start", r.captures_at_start).Set("end", r.end));
  }
  Json commands = Json::MakeArray();
  for (const RecordedCommand& c : m.commands) commands.Push(CommandJson(c));
  Json captures = Json::MakeArray();
  for (const RecordedCapture& c : m.captures) captures.Push(CaptureJson(c));
  Json out = Json::MakeObject();
  out.Set("format", kSessionFormat)
      .Set("tofarm_version", m.tofarm_version)
      .Set("created", m.created)
      .Set("command", m.command)
      .Set("source", m.source)
      .Set("camera", Json::MakeObject()
                         .Set("spec", m.camera_spec)
                         .Set("description", m.camera_description)
                         .Set("name", m.camera.name)
                         .Set("settings", settings)
                         .Set("model", tof::CameraConfigJson(m.camera)))
      .Set("arm", Json::MakeObject().Set("description", m.arm_description).Set("file", m.arm_file))
      .Set("plan_id", m.plan_id)
      .Set("invocation", invocation)
      .Set("finished", m.finished)
      .Set("runs", runs)
      .Set("commands", commands)
      .Set("captures", captures);
  return out.Dump(1) + "\n";
}

Manifest ReadManifest(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw std::runtime_error("session " + dir.string() + ": no such folder");
  }
  const std::filesystem::path path = dir / kManifestFile;
  if (!std::filesystem::exists(path, ec)) {
    throw std::runtime_error("session " + dir.string() + ": no " + kManifestFile +
                             " (not a tofarm session folder, or its recording never took a capture)");
  }
  const YamlNode root = YamlNode::LoadFile(path);
  if (!root.raw().IsMap()) root.Fail("", "expected a JSON object");
  const std::string format = root.RequiredString("format");
  if (format != kSessionFormat) {
    root.Fail("format", "'" + format + "' is not " + kSessionFormat + " (recorded by another tofarm version?)");
  }
  Manifest m;
  m.tofarm_version = root.RequiredString("tofarm_version");
  m.created = root.String("created", "");
  m.command = root.RequiredString("command");
  m.source = root.String("source", "");
  const YamlNode camera = root.Map("camera");
  m.camera_spec = camera.RequiredString("spec");
  m.camera_description = camera.String("description", "");
  const YamlNode settings = camera.Map("settings");
  if (settings.raw().IsMap()) {
    for (const auto& kv : settings.raw()) {
      const std::string key = kv.first.as<std::string>();
      m.camera_settings[key] = settings.RequiredNumber(key);
    }
  }
  m.camera = tof::ReadCameraConfig(camera.Map("model"));
  m.camera.name = camera.String("name", m.camera.name);
  const YamlNode arm = root.Map("arm");
  m.arm_description = arm.String("description", "");
  m.arm_file = arm.String("file", "");
  m.plan_id = root.String("plan_id", "");
  const YamlNode invocation = root.Map("invocation");
  if (invocation.raw().IsMap()) {
    for (const auto& kv : invocation.raw()) {
      const std::string key = kv.first.as<std::string>();
      m.invocation[key] = invocation.RequiredString(key);
    }
  }
  m.finished = root.Bool("finished", false);
  for (const YamlNode& r : root.List("runs")) {
    m.runs.push_back({r.String("started", ""), r.Integer("captures_at_start", 0, {0, 1e9}), r.String("end", "")});
  }
  for (const YamlNode& c : root.List("commands")) m.commands.push_back(ReadCommand(c));
  for (const YamlNode& c : root.List("captures")) {
    m.captures.push_back(ReadCapture(c));
    if (m.captures.back().index != static_cast<int>(m.captures.size())) {
      c.Fail("index", "capture " + std::to_string(m.captures.back().index) + " where capture " +
                          std::to_string(m.captures.size()) + " was expected (captures are numbered 1, 2, ... in order)");
    }
  }
  for (std::size_t i = 1; i < m.commands.size(); ++i) {
    if (m.commands[i].after_capture < m.commands[i - 1].after_capture ||
        m.commands[i].after_capture > static_cast<int>(m.captures.size())) {
      root.Fail("commands", "command " + std::to_string(i + 1) + " is out of order with the captures");
    }
  }
  root.CheckAllKeysUsed();
  return m;
}

}  // namespace tofarm::session

#include "tofarm/session/session_writer.h"

#include <cstdio>
#include <stdexcept>
#include <system_error>

#include "tofarm/common/file_io.h"
#include "tofarm/common/iso_time.h"
#include "tofarm/common/version.h"
#include "tofarm/session/capture_file.h"

namespace tofarm::session {
namespace {

namespace fs = std::filesystem;

std::string CaptureFolder(int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "captures/%04d", index);
  return buf;
}

void MakeFolder(const fs::path& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw std::runtime_error("session: cannot create the folder " + path.string() + ": " + ec.message());
}

}  // namespace

std::unique_ptr<SessionWriter> SessionWriter::Create(const fs::path& dir, Manifest header, const std::string& arm_text) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw std::runtime_error("--record " + dir.string() + ": not a folder");
    if (!fs::is_empty(dir, ec)) {
      const bool session = fs::exists(dir / kManifestFile, ec);
      throw std::runtime_error("--record " + dir.string() + ": the folder is not empty" +
                               (session ? " (it holds a session: continue it with --resume, or record into a new folder)"
                                        : "; a session is recorded into a new or empty folder"));
    }
  }
  MakeFolder(dir / "captures");
  auto owned = std::unique_ptr<SessionWriter>(new SessionWriter);
  SessionWriter& w = *owned;
  w.dir_ = dir;
  w.manifest_ = std::move(header);
  if (!w.manifest_.commands.empty() || !w.manifest_.captures.empty()) {
    throw std::invalid_argument("SessionWriter::Create: the header must have no commands or captures");
  }
  w.manifest_.tofarm_version = common::kVersion;
  w.manifest_.created = common::NowIso8601();
  w.manifest_.finished = false;
  w.manifest_.runs = {{w.manifest_.created, 0, ""}};
  if (!arm_text.empty()) {
    common::WriteFileAtomically(dir / "arm.yaml", arm_text);
    w.manifest_.arm_file = "arm.yaml";
  } else {
    w.manifest_.arm_file.clear();
  }
  w.Flush();
  return owned;
}

std::unique_ptr<SessionWriter> SessionWriter::Resume(const fs::path& dir) {
  auto owned = std::unique_ptr<SessionWriter>(new SessionWriter);
  SessionWriter& w = *owned;
  w.dir_ = dir;
  w.manifest_ = ReadManifest(dir);
  if (w.manifest_.finished) {
    throw std::runtime_error("--resume " + dir.string() + ": the session finished already (" +
                             std::to_string(w.manifest_.captures.size()) +
                             " captures); replay it with --camera replay:" + dir.string());
  }
  const int kept = w.captures();
  std::erase_if(w.manifest_.commands, [&](const RecordedCommand& c) { return c.after_capture >= kept; });
  // Capture folders the manifest does not list are the capture that was in progress.
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir / "captures", ec)) {
    const std::string name = e.path().filename().string();
    bool listed = false;
    for (const RecordedCapture& c : w.manifest_.captures) listed = listed || fs::path(c.folder).filename() == name;
    if (!listed) fs::remove_all(e.path(), ec);
  }
  if (!w.manifest_.runs.empty() && w.manifest_.runs.back().end.empty()) {
    w.manifest_.runs.back().end = "interrupted (the program ended without saying why)";
  }
  w.manifest_.runs.push_back({common::NowIso8601(), kept, ""});
  w.Flush();
  return owned;
}

SessionWriter::~SessionWriter() {
  if (closed_ || dir_.empty()) return;
  try {
    Flush();
  } catch (...) {
  }
}

void SessionWriter::AddCommand(RecordedCommand command) {
  command.after_capture = captures();
  manifest_.commands.push_back(std::move(command));
}

int SessionWriter::AddCapture(const tof::Frame& frame, int frames, double t_s) {
  RecordedCapture c;
  c.index = captures() + 1;
  c.folder = CaptureFolder(c.index);
  c.frames = frames;
  c.width = frame.width;
  c.height = frame.height;
  c.timestamp_s = frame.timestamp_s;
  c.t_s = t_s;
  c.time = common::NowIso8601();
  const fs::path final_folder = dir_ / c.folder;
  const fs::path partial = dir_ / (c.folder + ".partial");
  std::error_code ec;
  fs::remove_all(partial, ec);
  fs::remove_all(final_folder, ec);
  MakeFolder(partial);
  c.images = WriteCaptureImages(partial, frame);
  fs::rename(partial, final_folder, ec);
  if (ec) throw std::runtime_error("session: cannot rename " + partial.string() + ": " + ec.message());
  manifest_.captures.push_back(c);
  Flush();
  return c.index;
}

void SessionWriter::Flush() { common::WriteFileAtomically(dir_ / kManifestFile, ManifestJson(manifest_)); }

void SessionWriter::Finish() {
  manifest_.finished = true;
  if (!manifest_.runs.empty()) manifest_.runs.back().end = "finished";
  Flush();
  closed_ = true;
}

void SessionWriter::Interrupted(const std::string& why) {
  if (!manifest_.runs.empty()) manifest_.runs.back().end = "interrupted: " + why;
  Flush();
  closed_ = true;
}

}  // namespace tofarm::session

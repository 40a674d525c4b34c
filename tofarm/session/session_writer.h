#pragma once
/// Writes a session folder as it is recorded: the manifest (manifest.h) and one folder of
/// images per capture (capture_file.h). A capture's images go into `captures/NNNN.partial/`,
/// which is renamed to `captures/NNNN/` once complete, and the manifest, which lists it, is
/// then replaced atomically (common::WriteFileAtomically); so a crash loses at most the
/// capture in progress, and a folder the manifest does not list is never read.

#include <filesystem>
#include <memory>
#include <string>

#include "tofarm/session/manifest.h"
#include "tofarm/tof/frame.h"

namespace tofarm::session {

class SessionWriter {
 public:
  /// Starts a new session in `dir` (created; it may exist only as an empty folder) with
  /// `header` (its version, created time and first run are filled in here; its commands and
  /// captures must be empty). `arm_text`, when not empty, is copied to `<dir>/arm.yaml` and
  /// named by the manifest. Throws std::runtime_error naming the folder when it holds
  /// anything already (a session is never overwritten) or cannot be written.
  static std::unique_ptr<SessionWriter> Create(const std::filesystem::path& dir, Manifest header, const std::string& arm_text = "");

  /// Continues the session in `dir`: keeps its captures, drops the commands sent after its
  /// last capture (the interrupted pose is visited again) and any partial capture folder,
  /// and starts a new run. Throws as ReadManifest, and std::runtime_error when the session
  /// is finished already.
  static std::unique_ptr<SessionWriter> Resume(const std::filesystem::path& dir);

  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;
  /// Writes the manifest one last time if Finish or Interrupted was not called (a failure
  /// is ignored there: the last complete capture is on disk already).
  ~SessionWriter();

  const std::filesystem::path& dir() const { return dir_; }
  const Manifest& manifest() const { return manifest_; }
  int captures() const { return static_cast<int>(manifest_.captures.size()); }

  /// Records a command (in memory; it reaches the manifest with the next capture or at the
  /// end). `after_capture` is filled in here.
  void AddCommand(RecordedCommand command);
  /// Writes `frame`, the average of `frames` frames taken at controller time `t_s`, as the
  /// next capture, then the manifest. Returns its 1-based index. Throws std::runtime_error
  /// naming the file on a write failure (the session then ends at the previous capture).
  int AddCapture(const tof::Frame& frame, int frames, double t_s);
  /// Sets `key` = `value` in the manifest's invocation (written with the next capture or at
  /// the end).
  void Note(const std::string& key, const std::string& value) { manifest_.invocation[key] = value; }
  /// Writes the manifest now.
  void Flush();
  /// The command ended normally: marks the session finished and writes the manifest.
  void Finish();
  /// The command stopped early for `why`: notes it in the run and writes the manifest.
  void Interrupted(const std::string& why);

 private:
  SessionWriter() = default;
  std::filesystem::path dir_;
  Manifest manifest_;
  bool closed_ = false;
};

}  // namespace tofarm::session

#pragma once
/// The SSC-32 servo controller driver: implements ServoController over a ByteStream (a
/// SerialPort to the board, or a link to its emulator).
///
/// Safety: every pulse is checked against the channel's allowed range before anything is
/// sent; a pulse outside it is rejected (std::invalid_argument naming the channel), never
/// clamped. Before a channel's first command the driver asks the board (QP) whether it is
/// already driving the channel (a board left powered while the program restarted): if it is,
/// the move is timed like any other; if it is not, the command goes without T, since the
/// board ignores T when it does not know where the servo stands (the servo then moves at full
/// speed: command a safe home pose first); if the board does not answer, nothing is sent.
///
/// Replies are sequenced: every query waits `reply_timeout_s` for its answer; an answer that
/// does not come in time is still owed, and since the board answers in order, the next query
/// first reads every owed reply (one byte for Q and QP, a line up to CR for VER), waiting up to
/// `late_reply_limit_s`, so a late byte is never read as the next query's answer. After an
/// answer a query cannot have (a QP byte that is no pulse width, say) the count is unknown:
/// the next query first waits until the line has been quiet for `late_reply_limit_s`. An owed
/// reply that has not come within `late_reply_limit_s` is taken as never sent.

#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "tofarm/control/byte_stream.h"
#include "tofarm/control/servo_controller.h"

namespace tofarm::control {

struct Ssc32Options {
  /// Allowed pulse range per channel, µs; channels not listed allow 500–2500 µs.
  std::map<int, std::pair<double, double>> channel_limits_us;
  /// How long to wait for a reply byte (the guide: 50 µs–5 ms), s.
  double reply_timeout_s = 0.1;
  /// How long a late reply may still arrive and be recognised as late, s (the guide: replies
  /// come within 5 ms).
  double late_reply_limit_s = 1.0;
  /// Interval between Q polls while a move runs, s.
  double poll_interval_s = 0.01;
  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate() const;
};

class Ssc32Controller final : public ServoController {
 public:
  /// `link` must outlive the controller.
  explicit Ssc32Controller(ByteStream& link, Ssc32Options options = {});

  /// Throws std::invalid_argument (nothing sent) for a bad pulse or a move time outside
  /// {0} ∪ [1 ms, 65.535 s]: the board counts T in whole ms, so a shorter time would silently
  /// become T0, full speed (0 asks for full speed explicitly). Throws std::runtime_error
  /// (nothing sent) when the board does not answer the QP asked before a channel's first move.
  void Move(const std::vector<ChannelPulse>& pulses, double move_time_s) override;
  /// Sends STOP for each channel (one line each).
  void Stop(const std::vector<int>& channels) override;
  /// Polls Q until the board answers '.', at most `timeout_s`. False on timeout or when the
  /// board does not answer; last_error() says which.
  bool WaitUntilDone(double timeout_s) override;
  void Sleep(double duration_s) override;
  double Now() const override;

  /// The board's version string (VER), nullopt when it does not answer.
  std::optional<std::string> Version();
  /// The pulse width the board outputs on `channel` (QP), to 10 µs; 0 when the board sends no
  /// pulses on it; nullopt when it does not answer or answers a byte QP cannot give.
  std::optional<double> QueryPulse(int channel);
  /// Why the last WaitUntilDone / query failed; empty after a success.
  const std::string& last_error() const { return last_error_; }

 private:
  /// What a query that timed out still owes: one byte (Q, QP) or a line up to CR (VER).
  enum class Owed { kByte, kLine };
  /// Writes `command` after Resync(); the caller reads the reply.
  void SendQuery(const std::string& command);
  /// Reads one reply byte; on a timeout the reply is owed.
  std::optional<char> ReadReply(Owed kind);
  /// Reads the owed replies, or after a lost sync waits for a quiet line.
  void Resync();

  ByteStream& link_;
  Ssc32Options options_;
  /// Channels whose position the board knows (commanded by us, or QP said it drives them).
  std::set<int> commanded_;
  /// Replies of queries that timed out, oldest first.
  std::deque<Owed> owed_;
  /// True when the number of bytes still coming is unknown.
  bool lost_sync_ = false;
  std::string last_error_;
};

}  // namespace tofarm::control

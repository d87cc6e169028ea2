#pragma once
// Progress of a run on stderr: a bar on a terminal, plain lines (at most one every 2 s, and a last one) otherwise,
// or one JSON object per line. Private to the library and the command line.
#include <functional>
#include <string>

namespace morphcl {

enum class ProgressMode { none, bar, plain, json };

/// "auto" (bar when stderr is a terminal, else plain), "bar", "plain", "json" or "none"; Error(usage) otherwise.
ProgressMode parse_progress_mode(const std::string& name, bool stderr_is_terminal);

/// The text of one report of `done` of `total` frames after `elapsed` seconds (no trailing newline). fps is
/// done / elapsed (0 before any time has passed; 3 significant digits, whole numbers from 1000); the ETA is
/// (total - done) / fps (unknown until fps > 0).
///   bar:   "[#########.........]  12/24 frames  3.4 frames/s  ETA 0:04", 20 cells
///   plain: "morphcl: 12/24 frames (50%), 3.4 frames/s, ETA 0:04"
///   json:  {"frames_done":12,"frames_total":24,"fps":3.4,"eta_s":3.5} (eta_s null while unknown)
std::string format_progress(ProgressMode mode, long done, long total, double elapsed);

/// Seconds as "M:SS", or "H:MM:SS" from an hour, rounded to whole seconds; "?" when not finite or negative.
std::string format_duration(double seconds);

/// Reports a run's progress through `write` (which gets whole lines, or for the bar a "\r"-led redraw) as frames
/// come in; `clock` gives seconds (the steady clock by default; a test passes a fake one).
class Progress {
 public:
  using Clock = std::function<double()>;
  using Write = std::function<void(const std::string&)>;
  /// With always_final false, finish() reports only when update() has reported before: a run shorter than the
  /// interval then says nothing (the command line's "auto" mode, whose summary line follows anyway).
  Progress(ProgressMode mode, long total, Write write, Clock clock = {}, bool always_final = true);
  /// Frames done so far (not more than total); reports when the mode's interval has passed since the last report:
  /// 2 s for plain and json, 0.1 s for the bar.
  void update(long done);
  /// The last report (for every mode but none; see always_final); the bar ends its line. Later calls do nothing.
  void finish();

 private:
  ProgressMode mode_;
  long total_, done_ = 0;
  Write write_;
  Clock clock_;
  double start_ = 0, last_ = 0;
  bool finished_ = false, always_final_ = true, reported_ = false;
};

}  // namespace morphcl

// Progress reports: their text, and when to write them.
#include "cli/progress.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "morphcl/error.hpp"

namespace morphcl {

ProgressMode parse_progress_mode(const std::string& name, bool stderr_is_terminal) {
  if (name == "auto") return stderr_is_terminal ? ProgressMode::bar : ProgressMode::plain;
  if (name == "bar") return ProgressMode::bar;
  if (name == "plain") return ProgressMode::plain;
  if (name == "json") return ProgressMode::json;
  if (name == "none") return ProgressMode::none;
  throw Error(Exit::usage, "--progress " + name + ": expected auto, bar, plain, json or none");
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char text[64];
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  return text;
}

std::string format_progress(ProgressMode mode, long done, long total, double elapsed) {
  const double fps = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const bool eta_known = fps > 0;
  const double eta = eta_known ? static_cast<double>(total - done) / fps : 0.0;
  const std::string eta_text = eta_known ? format_duration(eta) : "?";
  char fps_text[32];
  std::snprintf(fps_text, sizeof fps_text, fps >= 1000 ? "%.0f" : "%.3g", fps);
  char text[256];
  switch (mode) {
    case ProgressMode::none:
      return "";
    case ProgressMode::bar: {
      constexpr int kCells = 20;
      const long filled = total > 0 ? done * kCells / total : kCells;
      std::string cells(static_cast<std::size_t>(kCells), '.');
      for (long k = 0; k < filled && k < kCells; ++k) cells[static_cast<std::size_t>(k)] = '#';
      std::snprintf(text, sizeof text, "[%s] %*ld/%ld frames  %s frames/s  ETA %s", cells.c_str(),
                    static_cast<int>(std::to_string(total).size()), done, total, fps_text, eta_text.c_str());
      return text;
    }
    case ProgressMode::plain: {
      const long percent = total > 0 ? done * 100 / total : 100;
      std::snprintf(text, sizeof text, "morphcl: %ld/%ld frames (%ld%%), %s frames/s, ETA %s", done, total, percent,
                    fps_text, eta_text.c_str());
      return text;
    }
    case ProgressMode::json: {
      char eta_json[32] = "null";
      if (eta_known) std::snprintf(eta_json, sizeof eta_json, "%.6g", eta);
      std::snprintf(text, sizeof text, "{\"frames_done\":%ld,\"frames_total\":%ld,\"fps\":%.6g,\"eta_s\":%s}", done,
                    total, fps, eta_json);
      return text;
    }
  }
  return "";
}

Progress::Progress(ProgressMode mode, long total, Write write, Clock clock, bool always_final)
    : mode_(mode), total_(total), write_(std::move(write)), clock_(std::move(clock)), always_final_(always_final) {
  if (!clock_) {
    const auto origin = std::chrono::steady_clock::now();
    clock_ = [origin] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - origin).count(); };
  }
  start_ = last_ = clock_();
}

void Progress::update(long done) {
  done_ = std::min(done, total_);
  if (mode_ == ProgressMode::none || finished_) return;
  const double now = clock_();
  const double interval = mode_ == ProgressMode::bar ? 0.1 : 2.0;
  if (now - last_ < interval) return;
  last_ = now;
  reported_ = true;
  const std::string text = format_progress(mode_, done_, total_, now - start_);
  write_(mode_ == ProgressMode::bar ? "\r" + text + "\x1b[K" : text + "\n");
}

void Progress::finish() {
  if (mode_ == ProgressMode::none || finished_) return;
  finished_ = true;
  if (!always_final_ && !reported_) return;
  const std::string text = format_progress(mode_, done_, total_, clock_() - start_);
  write_(mode_ == ProgressMode::bar ? "\r" + text + "\x1b[K\n" : text + "\n");
}

}  // namespace morphcl

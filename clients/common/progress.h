// A progress line for a person at a terminal: what a long command is doing (waiting for a
// server, planning, reading a large file, start 37 of 60), redrawn in place on stderr.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace trajlib::client {

/// One line of progress, drawn in place ("\r", the text, erase to the end of the line) only
/// where a person watches: on stderr when it is a terminal. Otherwise nothing is ever written,
/// so that logs, pipes and a --json document on stdout stay exactly as they were.
///
/// The line has a standing text (Show: "start 37/60") and, over it for a while, ticking ones
/// (Tick: "planning ... 12 s", redrawn every second by a thread of its own). Ticks nest: a Tick
/// during a Tick (waiting for the server while an import is sent) shows until its EndTick, and
/// then the outer one again. The text is cut to the terminal's width (a wrapped line could not
/// be redrawn in place) and its control characters become spaces. The methods are for one
/// thread; the ticking thread only draws, under a lock. The destructor erases the line.
class Progress {
 public:
  /// On `out` when `enabled`, `width` columns wide (0: the terminal's, else 80).
  Progress(std::FILE* out, bool enabled, int width = 0);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// The program's line on stderr: drawn when stderr is a terminal (isatty), else a Progress
  /// that draws nothing. One per process, so that everything a program shows shares one line.
  static Progress& OnStderr();

  /// Whether anything is drawn at all.
  bool enabled() const { return enabled_; }

  /// Makes `text` the standing line.
  void Show(const std::string& text);
  /// Ticks "TEXT ... N s" (N: whole seconds since this call) over the standing line, first
  /// after `delay` (a tick ended sooner draws nothing) and then every second, until its
  /// EndTick or a Clear.
  void Tick(const std::string& text,
            std::chrono::milliseconds delay = std::chrono::milliseconds(300));
  /// Ends the latest Tick: the one it was over, else the standing line, else none.
  void EndTick();
  /// Erases the line and forgets every text.
  void Clear();
  /// Writes `line` and a newline to `to` (stdout or stderr) with the progress line out of its
  /// way: erased before, drawn again after. For output while a progress line stands.
  void Print(std::FILE* to, const std::string& line);

 private:
  struct Ticking {
    std::string text;
    std::chrono::steady_clock::time_point since;
    std::chrono::steady_clock::time_point visible_from;
  };
  void StopTicker();
  void StartTicker();
  /// Under mu_: draws what stands (the latest visible tick, else the standing text), or erases
  /// the line.
  void DrawLocked();

  std::FILE* out_;
  const bool enabled_;
  size_t width_ = 80;
  std::mutex mu_;
  std::string standing_;
  std::vector<Ticking> ticks_;  ///< innermost last
  bool drawn_ = false;          ///< something is on the line now
  std::string shown_;           ///< what it is
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread ticker_;
};

/// A ClientOptions::on_server_wait for a program: while a call waits for a server to appear,
/// `line` ticks "waiting for a trajlib server on DDS domain N (up to T s) ... K s"; the tick
/// ends when the server is there or the wait gives up. Empty when `line` draws nothing.
std::function<void(bool waiting)> ServerWaitProgress(Progress& line, uint32_t domain,
                                                     std::chrono::nanoseconds timeout);

}  // namespace trajlib::client

// A progress line on a terminal (see progress.h).
#include "clients/common/progress.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <utility>
#include <vector>

#include "clients/common/json_output.h"

namespace trajlib::client {
namespace {

/// Columns the line may fill on `out`: one less than the terminal's, so that the cursor stays
/// on the line; `width` when given; else 79.
size_t LineWidth(std::FILE* out, int width) {
  if (width > 0) return static_cast<size_t>(width);
  winsize ws{};
  if (::ioctl(::fileno(out), TIOCGWINSZ, &ws) == 0 && ws.ws_col > 1) return ws.ws_col - 1u;
  return 79;
}

/// `text` as one line of at most `width` bytes, cut at a UTF-8 character boundary.
std::string OneLine(std::string text, size_t width) {
  for (char& c : text) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  }
  if (text.size() > width) {
    size_t cut = width;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
    text.resize(cut);
  }
  return text;
}

}  // namespace

Progress::Progress(std::FILE* out, bool enabled, int width)
    : out_(out), enabled_(enabled), width_(enabled ? LineWidth(out, width) : 80) {}

Progress::~Progress() { Clear(); }

Progress& Progress::OnStderr() {
  static Progress line(stderr, ::isatty(STDERR_FILENO) == 1);
  // From the first use on, an error line (json_output.h's ReportError) erases this line first.
  static const bool hooked = [] {
    before_error_line = [] { line.Clear(); };
    return true;
  }();
  (void)hooked;
  return line;
}

void Progress::Show(const std::string& text) {
  std::lock_guard<std::mutex> lock(mu_);
  standing_ = text;
  DrawLocked();
}

void Progress::Tick(const std::string& text, std::chrono::milliseconds delay) {
  if (!enabled_) return;
  StopTicker();
  {
    std::lock_guard<std::mutex> lock(mu_);
    const auto now = std::chrono::steady_clock::now();
    ticks_.push_back({text, now, now + delay});
  }
  StartTicker();
}

void Progress::EndTick() {
  if (!enabled_) return;
  StopTicker();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!ticks_.empty()) ticks_.pop_back();
    DrawLocked();
  }
  StartTicker();
}

void Progress::Clear() {
  StopTicker();
  std::lock_guard<std::mutex> lock(mu_);
  ticks_.clear();
  standing_.clear();
  DrawLocked();
}

void Progress::Print(std::FILE* to, const std::string& line) {
  std::lock_guard<std::mutex> lock(mu_);
  if (enabled_ && drawn_) {
    std::fputs("\r\033[K", out_);
    std::fflush(out_);
    drawn_ = false;
    shown_.clear();
  }
  std::fprintf(to, "%s\n", line.c_str());
  std::fflush(to);
  DrawLocked();
}

void Progress::StartTicker() {
  std::lock_guard<std::mutex> lock(mu_);
  if (ticks_.empty()) return;
  stop_ = false;
  // Polls ten times a second and draws when the text changed: a tick's delay and its seconds
  // both show within 0.1 s.
  ticker_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(mu_);
    while (!stop_) {
      DrawLocked();
      wake_.wait_for(lock, std::chrono::milliseconds(100), [this] { return stop_; });
    }
  });
}

void Progress::StopTicker() {
  if (!ticker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  ticker_.join();
}

void Progress::DrawLocked() {
  if (!enabled_) return;
  std::string text = standing_;
  const auto now = std::chrono::steady_clock::now();
  for (auto t = ticks_.rbegin(); t != ticks_.rend(); ++t) {
    if (now < t->visible_from) continue;  // not yet: an outer tick or the standing text shows
    const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(now - t->since).count();
    text = t->text + " ... " + std::to_string(seconds) + " s";
    break;
  }
  text = OneLine(std::move(text), width_);
  if (drawn_ && text == shown_) return;
  if (text.empty()) {
    if (drawn_) std::fputs("\r\033[K", out_);
    drawn_ = false;
  } else {
    std::fprintf(out_, "\r%s\033[K", text.c_str());
    drawn_ = true;
  }
  shown_ = text;
  std::fflush(out_);
}

std::function<void(bool waiting)> ServerWaitProgress(Progress& line, uint32_t domain,
                                                     std::chrono::nanoseconds timeout) {
  if (!line.enabled()) return nullptr;
  char limit[32];
  std::snprintf(limit, sizeof limit, "%g", std::chrono::duration<double>(timeout).count());
  const std::string text = "waiting for a trajlib server on DDS domain " + std::to_string(domain) +
                           " (up to " + limit + " s)";
  Progress* shown = &line;
  return [shown, text](bool waiting) {
    if (waiting) {
      shown->Tick(text);
    } else {
      shown->EndTick();
    }
  };
}

}  // namespace trajlib::client

#include "osimskin/core/progress.hpp"

#include <unistd.h>
#include <cstdio>

#include <fmt/format.h>

namespace osimskin {

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

Progress::Progress(std::string label, std::size_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled && stderr_is_terminal()),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { finish(); }

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double Progress::rate() const {
  const double t = elapsed_seconds();
  return t > 0 ? static_cast<double>(done_) / t : 0.0;
}

void Progress::update(std::size_t done) {
  done_ = done;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  draw(false);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (enabled_) draw(true);
}

void Progress::draw(bool final_line) {
  const double r = rate();
  const double left = r > 0 && total_ > done_ ? static_cast<double>(total_ - done_) / r : 0.0;
  const int width = 24;
  const int filled =
      total_ ? static_cast<int>(width * static_cast<double>(done_) / static_cast<double>(total_)) : width;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(width, '.');
  const std::string line =
      final_line ? fmt::format("\r{} [{}] {}/{} in {:.1f} s ({:.0f}/s)\x1b[K\n", label_, bar, done_, total_,
                               elapsed_seconds(), r)
                 : fmt::format("\r{} [{}] {}/{} {:.0f}/s, {:.1f} s left\x1b[K", label_, bar, done_, total_, r, left);
  std::fputs(line.c_str(), stderr);
  std::fflush(stderr);
}

}  // namespace osimskin

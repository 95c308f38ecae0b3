// Progress on a terminal for long work: frames done, rate and time left, redrawn in place on
// stderr at most a few times a second. Silent when stderr is not a terminal or when quiet.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace osimskin {

class Progress {
 public:
  Progress(std::string label, std::size_t total, bool enabled);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Marks `done` items finished (cheap to call for every item).
  void update(std::size_t done);
  // Final line (newline); called by the destructor if not called before.
  void finish();

  // Items per second so far.
  double rate() const;
  double elapsed_seconds() const;

 private:
  void draw(bool final_line);

  std::string label_;
  std::size_t total_;
  std::size_t done_ = 0;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

// Whether stderr is an interactive terminal.
bool stderr_is_terminal();

}  // namespace osimskin

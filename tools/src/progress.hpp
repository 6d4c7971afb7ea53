#pragma once
// A progress bar on standard error, only when it is a terminal (docs/architecture.md: work longer
// than a second shows one). Redrawn at most ten times a second; finish() clears the line.

#include <chrono>
#include <cstdint>
#include <string>

namespace cavemap::tools {

class Progress {
 public:
  explicit Progress(std::string label);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void update(std::uint64_t done, std::uint64_t total);
  void set_label(std::string label) { label_ = std::move(label); }
  void finish();

 private:
  std::string label_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_{};
};

}  // namespace cavemap::tools

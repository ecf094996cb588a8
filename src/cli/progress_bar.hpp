#pragma once
// Terminal progress bar on stderr: share done, items/s, ETA. Silent when stderr is not a terminal.

#include <chrono>
#include <cstdint>
#include <string>

#include "esvo/common/progress.hpp"

namespace esvo::cli {

class ProgressBar final : public ProgressSink {
 public:
  // `label` e.g. "run"; `unit` e.g. "ev". Disabled when `quiet` or stderr is not a TTY.
  ProgressBar(std::string label, std::string unit, bool quiet);
  void update(double fraction, std::uint64_t items) override;
  void finish() override;
  [[nodiscard]] bool enabled() const noexcept { return enabled_; }

 private:
  std::string label_;
  std::string unit_;
  bool enabled_ = false;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace esvo::cli

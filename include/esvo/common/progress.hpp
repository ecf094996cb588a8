#pragma once
// Progress reporting seam for long work (run, simulate, batch). The library reports; the CLI decides
// whether and how to show it (a bar on stderr only when stderr is a terminal). Reporting never
// changes results.

#include <cstdint>

namespace esvo {

class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  // `fraction` of the work done in [0, 1]; `items` processed so far (events for run and simulate).
  virtual void update(double fraction, std::uint64_t items) = 0;
  virtual void finish() {}
};

}  // namespace esvo

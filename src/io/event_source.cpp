#include "esvo/io/event_source.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "esvo/common/check.hpp"
#include "esvo/common/error.hpp"

namespace esvo::io {
namespace {

void check_chunk(const EventChunk& c, const SequenceInfo& info, const char* camera) {
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i > 0 && c.t_us[i] < c.t_us[i - 1]) {
      throw DataError(fmt::format("{}: {} event {} has t = {} µs, before the previous event ({} µs)", info.description,
                                  camera, i, c.t_us[i], c.t_us[i - 1]));
    }
    if (!info.sensor.contains(c.x[i], c.y[i])) {
      throw DataError(fmt::format("{}: {} event {} at ({}, {}) is outside the {}x{} sensor", info.description, camera,
                                  i, c.x[i], c.y[i], info.sensor.width_px, info.sensor.height_px));
    }
  }
}

class MemorySource final : public StereoEventSource {
 public:
  MemorySource(SequenceInfo info, EventChunk left, EventChunk right)
      : info_(std::move(info)), left_(std::move(left)), right_(std::move(right)) {
    check_chunk(left_, info_, "left");
    check_chunk(right_, info_, "right");
    info_.num_left = left_.size();
    info_.num_right = right_.size();
    if (info_.span.empty()) {
      std::int64_t lo = std::numeric_limits<std::int64_t>::max();
      std::int64_t hi = std::numeric_limits<std::int64_t>::min();
      for (const EventChunk* c : {&left_, &right_}) {
        if (!c->empty()) {
          lo = std::min(lo, c->t_us.front());
          hi = std::max(hi, c->t_us.back() + 1);
        }
      }
      info_.span = lo <= hi ? TimeWindow{lo, hi} : TimeWindow{0, 0};
    }
  }
  const SequenceInfo& info() const noexcept override { return info_; }
  bool read(const TimeWindow& window, StereoEventChunk* out) override {
    ESVO_CHECK(window.begin_us >= last_end_us_) << "windows must be requested in increasing order";
    last_end_us_ = window.end_us;
    out->window = window;
    out->left.clear();
    out->right.clear();
    if (window.begin_us >= info_.span.end_us) return false;
    slice(left_, window, &left_pos_, &out->left);
    slice(right_, window, &right_pos_, &out->right);
    return true;
  }

 private:
  static void slice(const EventChunk& all, const TimeWindow& w, std::size_t* pos, EventChunk* out) {
    const auto begin =
        std::lower_bound(all.t_us.begin() + static_cast<std::ptrdiff_t>(*pos), all.t_us.end(), w.begin_us);
    const auto end = std::lower_bound(begin, all.t_us.end(), w.end_us);
    const auto b = static_cast<std::size_t>(begin - all.t_us.begin());
    const auto e = static_cast<std::size_t>(end - all.t_us.begin());
    out->append(all, b, e);
    *pos = e;
  }
  SequenceInfo info_;
  EventChunk left_, right_;
  std::size_t left_pos_ = 0, right_pos_ = 0;
  std::int64_t last_end_us_ = std::numeric_limits<std::int64_t>::min();
};

}  // namespace

std::unique_ptr<StereoEventSource> make_memory_source(SequenceInfo info, EventChunk left, EventChunk right) {
  return std::make_unique<MemorySource>(std::move(info), std::move(left), std::move(right));
}

ChunkCursor::ChunkCursor(StereoEventSource& source, std::int64_t chunk_us, TimeWindow limit)
    : source_(source), chunk_us_(chunk_us), limit_(limit), next_begin_us_(limit.begin_us) {
  ESVO_CHECK(chunk_us > 0) << "chunk length must be positive";
}

bool ChunkCursor::next(StereoEventChunk* out) {
  if (next_begin_us_ >= limit_.end_us) return false;
  const TimeWindow w{next_begin_us_, std::min(limit_.end_us, next_begin_us_ + chunk_us_)};
  next_begin_us_ = w.end_us;
  source_.read(w, out);
  return true;
}

double ChunkCursor::fraction_done() const noexcept {
  const auto total = limit_.duration_us();
  return total > 0 ? static_cast<double>(next_begin_us_ - limit_.begin_us) / static_cast<double>(total) : 1.0;
}

}  // namespace esvo::io

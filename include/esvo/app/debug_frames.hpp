#pragma once
// `run --debug-frames SPEC`: a PNG per chosen estimate (README "Output formats": debug_frames/).
// SPEC: comma-separated estimate indices (0-based lines of estimates.jsonl) and inclusive ranges, and/or
// `failed` (every failed estimate): "12,40-45", "failed", "failed,100". Pictures never change results.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "esvo/pipeline/frame_observer.hpp"

namespace esvo::app {

struct DebugFrameSpec {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ranges;  // inclusive [first, last]
  bool failed = false;
  [[nodiscard]] bool contains(std::uint64_t index) const noexcept;
};

// Throws ConfigError naming --debug-frames and what was expected.
[[nodiscard]] DebugFrameSpec parse_debug_frame_spec(std::string_view text);

// Size in pixels of the picture of a frame whose rectified images are rect_width x rect_height.
struct ImageSize {
  int width = 0;
  int height = 0;
};
[[nodiscard]] ImageSize debug_frame_size(int rect_width, int rect_height) noexcept;

// The picture of one frame, PNG-encoded.
[[nodiscard]] std::vector<unsigned char> render_debug_frame_png(const pipeline::FrameSnapshot& snapshot);

// The numbers behind the picture (README "Debug frames"), as JSON text: times, rectified camera,
// R_rect_raw (raw left camera -> rectified left frame, to compare with raw-frame poses), the prior and
// estimated T_cur_ref, the circular matches and the inliers.
[[nodiscard]] std::string debug_frame_json(const pipeline::FrameSnapshot& snapshot, const SO3& R_rect_raw);

// Writes <dir>/<estimate index, 6 digits>.png and .json atomically for each chosen estimate; creates
// `dir` with the first one (none chosen: no directory).
class DebugFrameWriter final : public pipeline::FrameObserver {
 public:
  // R_rect_raw: the rig's raw left -> rectified left rotation, written into each JSON file.
  DebugFrameWriter(DebugFrameSpec spec, std::filesystem::path dir, const SO3& R_rect_raw);
  [[nodiscard]] bool wants(std::uint64_t estimate_index) override { return spec_.contains(estimate_index); }
  [[nodiscard]] bool wants_failed() override { return spec_.failed; }
  void on_frame(const pipeline::FrameSnapshot& snapshot) override;
  [[nodiscard]] std::uint64_t written() const noexcept { return written_; }
  [[nodiscard]] const std::filesystem::path& dir() const noexcept { return dir_; }

 private:
  DebugFrameSpec spec_;
  std::filesystem::path dir_;
  SO3 R_rect_raw_;
  std::uint64_t written_ = 0;
};

}  // namespace esvo::app

#pragma once
// TUM trajectory files: one pose per line, `t tx ty tz qx qy qz qw`, `#` comment lines.
//
// Writing (our own trajectories): the pose is T_world_cam; t is printed from integer µs as seconds
// with exactly 6 decimals (never through a double), positions with 9 decimals, the quaternion
// normalised with qw >= 0 and 9 decimals. Header comment lines state the frame and time base.
//
// Reading (ours and foreign files, e.g. references and published trajectories): timestamps are read
// exactly as written into int64 nanoseconds, so that association equals rpg_trajectory_evaluation's.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "esvo/geometry/se3.hpp"

namespace esvo::io {

struct Trajectory {
  std::vector<std::int64_t> t_ns;  // strictly as written in the file, in nanoseconds
  std::vector<SE3> poses;          // T_world_body of whatever body the file describes
  [[nodiscard]] std::size_t size() const noexcept { return t_ns.size(); }
  [[nodiscard]] bool empty() const noexcept { return t_ns.empty(); }
};

// Throws IoError (unreadable file) or DataError (a malformed line: names the file, the line number and
// what was expected). Lines whose quaternion is all zeros are rejected as malformed.
[[nodiscard]] Trajectory read_tum(const std::filesystem::path& path);
[[nodiscard]] Trajectory parse_tum(const std::string& text, const std::string& source_name);

// One TUM line for time `t_us` (µs) and pose `T`, without the newline.
[[nodiscard]] std::string format_tum_line(std::int64_t t_us, const SE3& T);

// Writes `header_lines` (each prefixed with "# ") and then one line per pose, atomically.
void write_tum(const std::filesystem::path& path, const std::vector<std::int64_t>& t_us, const std::vector<SE3>& poses,
               const std::vector<std::string>& header_lines);

}  // namespace esvo::io

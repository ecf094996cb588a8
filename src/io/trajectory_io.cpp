#include "esvo/io/trajectory_io.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <string_view>

#include "esvo/common/check.hpp"
#include "esvo/common/error.hpp"
#include "esvo/common/time.hpp"
#include "esvo/io/atomic_file.hpp"

namespace esvo::io {
namespace {

std::vector<std::string_view> split_ws(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r' || line[i] == ',')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r' && line[i] != ',') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

bool parse_double(std::string_view s, double* value) {
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
  return ec == std::errc() && ptr == s.data() + s.size();
}

}  // namespace

Trajectory parse_tum(const std::string& text, const std::string& source_name) {
  Trajectory traj;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_no;
    const auto fields = split_ws(line);
    if (fields.empty() || fields[0].starts_with("#")) {
      if (end == text.size()) break;
      continue;
    }
    if (fields.size() != 8) {
      throw DataError(fmt::format("{}:{}: expected 8 columns 't tx ty tz qx qy qz qw', found {}", source_name, line_no,
                                  fields.size()));
    }
    const auto t_ns = parse_seconds_to_ns(fields[0]);
    if (!t_ns) throw DataError(fmt::format("{}:{}: timestamp '{}' is not a number", source_name, line_no, fields[0]));
    double v[7];
    for (int k = 0; k < 7; ++k) {
      if (!parse_double(fields[static_cast<std::size_t>(k) + 1], &v[k]) || !std::isfinite(v[k])) {
        throw DataError(fmt::format("{}:{}: column {} '{}' is not a finite number", source_name, line_no, k + 2,
                                    fields[static_cast<std::size_t>(k) + 1]));
      }
    }
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (q.norm() < 1e-9) {
      throw DataError(fmt::format("{}:{}: quaternion is zero", source_name, line_no));
    }
    traj.t_ns.push_back(*t_ns);
    traj.poses.emplace_back(SO3(q), Vec3(v[0], v[1], v[2]));
    if (end == text.size()) break;
  }
  return traj;
}

Trajectory read_tum(const std::filesystem::path& path) { return parse_tum(read_file(path), path.string()); }

std::string format_tum_line(std::int64_t t_us, const SE3& T) {
  Eigen::Quaterniond q = T.so3().quaternion().normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3& p = T.translation();
  // Print -0 as 0 so that byte comparisons do not depend on the sign of zero.
  auto z = [](double x) { return x == 0.0 ? 0.0 : x; };
  return fmt::format("{} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}", format_us_as_seconds(t_us), z(p.x()),
                     z(p.y()), z(p.z()), z(q.x()), z(q.y()), z(q.z()), z(q.w()));
}

void write_tum(const std::filesystem::path& path, const std::vector<std::int64_t>& t_us, const std::vector<SE3>& poses,
               const std::vector<std::string>& header_lines) {
  ESVO_CHECK(t_us.size() == poses.size()) << "timestamps and poses differ in length";
  std::string out;
  out.reserve(96 * (poses.size() + header_lines.size() + 1));
  for (const auto& h : header_lines) {
    out += "# ";
    out += h;
    out += '\n';
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    out += format_tum_line(t_us[i], poses[i]);
    out += '\n';
  }
  write_file_atomic(path, out);
}

}  // namespace esvo::io

#include "esvo/app/debug_frames.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>

#include "esvo/common/error.hpp"
#include "esvo/common/time.hpp"
#include "esvo/io/atomic_file.hpp"
#include "png.hpp"

namespace esvo::app {
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// SPEC

bool DebugFrameSpec::contains(std::uint64_t index) const noexcept {
  return std::any_of(ranges.begin(), ranges.end(),
                     [index](const auto& r) { return r.first <= index && index <= r.second; });
}

namespace {

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

// A decimal estimate index (digits only); nullopt otherwise or on overflow.
std::optional<std::uint64_t> parse_index(std::string_view s) noexcept {
  s = trim(s);
  if (s.empty() || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; })) return std::nullopt;
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return value;
}

}  // namespace

DebugFrameSpec parse_debug_frame_spec(std::string_view text) {
  const auto bad = [text](const std::string& why) {
    return ConfigError("--debug-frames",
                       {{"--debug-frames", fmt::format("= \"{}\": {}; expected comma-separated estimate indices and "
                                                       "ranges (e.g. 12,40-45) and/or `failed`",
                                                       text, why)}});
  };
  DebugFrameSpec spec;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t comma = text.find(',', pos);
    const std::string_view item = trim(text.substr(pos, comma == std::string_view::npos ? comma : comma - pos));
    if (item.empty()) throw bad("an empty item");
    if (item == "failed") {
      spec.failed = true;
    } else {
      const std::size_t dash = item.find('-');
      const std::optional<std::uint64_t> first = parse_index(item.substr(0, dash));
      const std::optional<std::uint64_t> last =
          dash == std::string_view::npos ? first : parse_index(item.substr(dash + 1));
      if (!first || !last) throw bad(fmt::format("\"{}\" is neither an index, a range first-last nor `failed`", item));
      if (*last < *first) throw bad(fmt::format("the range \"{}\" ends before it starts", item));
      spec.ranges.emplace_back(*first, *last);
    }
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  return spec;
}

// ---------------------------------------------------------------------------------------------
// The picture

namespace {

constexpr int kGap = 8;            // between the two images
constexpr int kHeader = 94;        // four text lines
constexpr int kFooter = 26;        // the legend
constexpr int kShift = 4;          // sub-pixel bits of the drawing calls
constexpr int kTargetWidth = 700;  // each image is scaled up by an integer factor to about this width

// Colours (BGR).
const cv::Scalar kText(235, 235, 235);
const cv::Scalar kReference(255, 255, 0);   // cyan: reference stereo features, lines across
const cv::Scalar kPredicted(255, 120, 40);  // blue: reference -> prior projection
const cv::Scalar kEstimated(0, 215, 255);   // yellow: reference -> estimate's projection
const cv::Scalar kInlier(60, 220, 60);      // green: measured flow of an inlier quad
const cv::Scalar kOutlier(50, 50, 255);     // red: measured flow of an outlier quad
const cv::Scalar kSample(255, 60, 255);     // magenta: the chosen RANSAC sample

constexpr std::size_t kMaxLinesAcross = 60;
std::size_t line_stride(std::size_t n) noexcept {
  return std::max<std::size_t>(1, (n + kMaxLinesAcross - 1) / kMaxLinesAcross);
}

int scale_for(int rect_width) noexcept { return std::max(1, kTargetWidth / std::max(1, rect_width)); }

// Draws in the coordinates of one image panel: rectified pixel (u, v) -> its scaled pixel centre.
struct Panel {
  int x0 = 0, y0 = 0, scale = 1;
  [[nodiscard]] cv::Point at(const Vec2& p) const noexcept {
    const double k = 1 << kShift;
    return {static_cast<int>(std::lround((x0 + (p.x() + 0.5) * scale) * k)),
            static_cast<int>(std::lround((y0 + (p.y() + 0.5) * scale) * k))};
  }
};

void line(cv::Mat& img, const cv::Point& a, const cv::Point& b, const cv::Scalar& colour, int thickness = 1) {
  cv::line(img, a, b, colour, thickness, cv::LINE_AA, kShift);
}
void dot(cv::Mat& img, const cv::Point& p, int radius, const cv::Scalar& colour, int thickness = -1) {
  cv::circle(img, p, radius << kShift, colour, thickness, cv::LINE_AA, kShift);
}

void surface_to(const pipeline::SurfaceImage& s, int scale, cv::Mat roi) {
  if (s.width <= 0 || s.height <= 0) return;
  cv::Mat grey(s.height, s.width, CV_8UC1);
  for (int v = 0; v < s.height; ++v) {
    for (int u = 0; u < s.width; ++u) {
      const float x =
          s.values[static_cast<std::size_t>(v) * static_cast<std::size_t>(s.width) + static_cast<std::size_t>(u)];
      grey.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0F, 1.0F) * 255.0F));
    }
  }
  cv::Mat big;
  cv::resize(grey, big, cv::Size(s.width * scale, s.height * scale), 0, 0, cv::INTER_NEAREST);
  cv::cvtColor(big, roi, cv::COLOR_GRAY2BGR);
}

void text(cv::Mat& img, const std::string& s, int x, int y, const cv::Scalar& colour = kText) {
  cv::putText(img, s, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
}

std::string motion_text(const SE3& T) {
  return fmt::format("|t| {:.4f} m, |r| {:.3f} deg", T.translation().norm(),
                     T.so3().angle() * 180.0 / std::numbers::pi);
}

void header(cv::Mat& img, const pipeline::FrameSnapshot& s) {
  const pipeline::EstimateRecord& r = s.record;
  text(img,
       fmt::format("estimate {:06d}   t {} s   status {}   {}", s.estimate_index, format_us_as_seconds(r.t_us),
                   r.status, r.reference ? "becomes the reference" : "keeps the reference"),
       8, 20);
  const std::string rmse = r.inliers > 0 && std::isfinite(r.rmse_px) ? fmt::format("{:.3f} px", r.rmse_px) : "-";
  text(img,
       fmt::format("left events {}   corners L/R {}/{}   reference features {}   stereo {}   temporal {}   circular {}",
                   r.left_events, r.corners_left, r.corners_right, s.reference.size(), r.stereo_matches,
                   r.temporal_matches, r.circular_matches),
       8, 42);
  text(img,
       fmt::format("RANSAC hypotheses {}   inliers {}   rmse {}   Gauss-Newton iterations {}", r.ransac_hypotheses,
                   r.inliers, rmse, r.gn_iterations),
       8, 64);
  text(img,
       fmt::format("T_cur_ref prior: {}   estimate: {}", motion_text(s.T_cur_ref_prior),
                   s.T_cur_ref_estimate ? motion_text(*s.T_cur_ref_estimate) : std::string("none")),
       8, 86);
}

void legend(cv::Mat& img, int y, std::size_t every) {
  const std::string reference =
      every > 1 ? fmt::format("reference stereo (1 in {} lines across)", every) : std::string("reference stereo");
  const std::pair<cv::Scalar, std::string> items[] = {{kReference, reference},
                                                      {kPredicted, "predicted flow (prior)"},
                                                      {kEstimated, "estimated flow"},
                                                      {kInlier, "measured flow, inlier"},
                                                      {kOutlier, "measured flow, outlier"},
                                                      {kSample, "RANSAC sample"}};
  int x = 8;
  for (const auto& [colour, label] : items) {
    cv::rectangle(img, cv::Rect(x, y - 10, 14, 10), colour, cv::FILLED);
    x += 20;
    text(img, label, x, y);
    int baseline = 0;
    x += cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &baseline).width + 18;
  }
}

}  // namespace

ImageSize debug_frame_size(int rect_width, int rect_height) noexcept {
  const int s = scale_for(rect_width);
  return {2 * rect_width * s + kGap, kHeader + rect_height * s + kFooter};
}

std::vector<unsigned char> render_debug_frame_png(const pipeline::FrameSnapshot& s) {
  const int w = s.surface_left.width, h = s.surface_left.height;
  const int scale = scale_for(w);
  const ImageSize size = debug_frame_size(w, h);
  cv::Mat img(size.height, size.width, CV_8UC3, cv::Scalar(40, 40, 40));
  const Panel left{0, kHeader, scale};
  const Panel right{w * scale + kGap, kHeader, scale};
  surface_to(s.surface_left, scale, img(cv::Rect(left.x0, left.y0, w * scale, h * scale)));
  if (s.surface_right.width == w && s.surface_right.height == h) {
    surface_to(s.surface_right, scale, img(cv::Rect(right.x0, right.y0, w * scale, h * scale)));
  }

  // Stereo matches of the reference as lines across, translucent and at most kMaxLinesAcross of them
  // (every k-th), so that the surfaces stay readable.
  const std::size_t every = line_stride(s.reference.size());
  cv::Mat across = img.clone();
  for (std::size_t i = 0; i < s.reference.size(); i += every) {
    line(across, left.at(s.reference[i].left), right.at(s.reference[i].right), kReference);
  }
  cv::addWeighted(across, 0.4, img, 0.6, 0.0, img);
  // Each reference feature and where the prior predicted it (the centre of the temporal search).
  for (const pipeline::StereoPair& f : s.reference) {
    dot(img, left.at(f.left), 2, kReference);
    dot(img, right.at(f.right), 2, kReference);
    if (const auto p = pipeline::project_reference(f, s.camera, s.T_cur_ref_prior)) {
      line(img, left.at(f.left), left.at(*p), kPredicted);
    }
  }
  // The circular quads: measured flow prev -> cur (inliers / outliers), the estimate's projection.
  std::vector<bool> inlier(s.quads.size(), false);
  for (const std::uint32_t i : s.inliers) {
    if (i < inlier.size()) inlier[i] = true;
  }
  for (std::size_t i = 0; i < s.quads.size(); ++i) {
    const QuadMatch& q = s.quads[i];
    const cv::Scalar& colour = inlier[i] ? kInlier : kOutlier;
    line(img, left.at(q.prev_left), left.at(q.cur_left), colour, 3);
    dot(img, left.at(q.cur_left), 2, colour);
    dot(img, right.at(q.cur_right), 2, colour);
    // On top, thin: where the estimate puts the point (inside the measured line where it agrees).
    if (s.T_cur_ref_estimate) {
      if (const auto p = pipeline::project_reference({q.prev_left, q.prev_right}, s.camera, *s.T_cur_ref_estimate)) {
        line(img, left.at(q.prev_left), left.at(*p), kEstimated);
      }
    }
  }
  for (const auto& sample : s.record.samples) {
    for (const std::uint32_t i : sample) {
      if (i >= s.quads.size()) continue;
      dot(img, left.at(s.quads[i].cur_left), 7, kSample, 2);
      dot(img, right.at(s.quads[i].cur_right), 7, kSample, 2);
    }
  }
  header(img, s);
  legend(img, size.height - 8, every);

  return encode_png_bgr(img.ptr<std::uint8_t>(0), img.cols, img.rows, img.step[0]);
}

// ---------------------------------------------------------------------------------------------
// The numbers

namespace {

nlohmann::json matrix_json(const Mat3& R) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({R(r, 0), R(r, 1), R(r, 2)});
  return rows;
}

nlohmann::json motion_json(const SE3& T) {
  const Vec3 t = T.translation();
  return {{"R", matrix_json(T.rotation_matrix())}, {"t", {t.x(), t.y(), t.z()}}};
}

}  // namespace

std::string debug_frame_json(const pipeline::FrameSnapshot& s, const SO3& R_rect_raw) {
  nlohmann::json j;
  j["schema_version"] = 1;
  j["estimate_index"] = s.estimate_index;
  j["t_us"] = s.record.t_us;
  j["reference_t_us"] = s.reference_t_us;
  j["status"] = s.record.status;
  j["camera"] = {{"f", s.camera.f}, {"cx", s.camera.cx}, {"cy", s.camera.cy}, {"baseline_m", s.camera.baseline_m}};
  j["R_rect_raw"] = matrix_json(R_rect_raw.matrix());
  j["T_cur_ref_prior"] = motion_json(s.T_cur_ref_prior);
  j["T_cur_ref_estimate"] = s.T_cur_ref_estimate ? motion_json(*s.T_cur_ref_estimate) : nlohmann::json(nullptr);
  j["quad_columns"] = {"prev_left_u", "prev_left_v", "prev_right_u", "prev_right_v",
                       "cur_left_u",  "cur_left_v",  "cur_right_u",  "cur_right_v"};
  nlohmann::json quads = nlohmann::json::array();
  for (const QuadMatch& q : s.quads) {
    quads.push_back({q.prev_left.x(), q.prev_left.y(), q.prev_right.x(), q.prev_right.y(), q.cur_left.x(),
                     q.cur_left.y(), q.cur_right.x(), q.cur_right.y()});
  }
  j["quads"] = std::move(quads);
  j["inliers"] = s.inliers;
  return j.dump() + "\n";
}

// ---------------------------------------------------------------------------------------------
// The writer

DebugFrameWriter::DebugFrameWriter(DebugFrameSpec spec, fs::path dir, const SO3& R_rect_raw)
    : spec_(std::move(spec)), dir_(std::move(dir)), R_rect_raw_(R_rect_raw) {}

void DebugFrameWriter::on_frame(const pipeline::FrameSnapshot& snapshot) {
  const std::vector<unsigned char> png = render_debug_frame_png(snapshot);
  if (written_ == 0) {
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec) throw IoError(fmt::format("{}: cannot create directory ({})", dir_.string(), ec.message()));
  }
  io::write_file_atomic(dir_ / fmt::format("{:06d}.png", snapshot.estimate_index),
                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  io::write_file_atomic(dir_ / fmt::format("{:06d}.json", snapshot.estimate_index),
                        debug_frame_json(snapshot, R_rect_raw_));
  ++written_;
}

}  // namespace esvo::app

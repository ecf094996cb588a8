#include "esvo/eval/report_text.hpp"

#include <fmt/format.h>

#include <cmath>

#include "esvo/io/atomic_file.hpp"

namespace esvo::eval {
namespace {

std::string ns_text(std::int64_t t_ns) {
  const bool negative = t_ns < 0;
  const std::uint64_t mag = negative ? static_cast<std::uint64_t>(-(t_ns + 1)) + 1u : static_cast<std::uint64_t>(t_ns);
  return fmt::format("{}{}.{:09d}", negative ? "-" : "", mag / 1'000'000'000ull, mag % 1'000'000'000ull);
}

std::string v(double x, int decimals) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return fmt::format("{:.{}f}", x, decimals);
}

}  // namespace

std::string format_evaluation_table(const EvaluationResult& r, const std::string& title) {
  std::string out;
  if (!title.empty()) out += title + "\n";
  const std::string align(config::enum_name(kAlignmentNames, r.alignment));
  out += fmt::format("alignment          {} over {} (scale {})\n", align,
                     r.align_frames < 0 ? fmt::format("all {} matched poses", r.transform.frames_used)
                                        : fmt::format("the first {} matched poses", r.transform.frames_used),
                     v(r.transform.scale, 6));
  out += fmt::format("reference frame    {}\n",
                     r.ref_extrinsic_given ? "through the given T_ref_cam" : "identity T_ref_cam (same body assumed)");
  out += fmt::format("association        {} of {} estimate poses within {} s ({} in the span){}\n", r.matches.size(),
                     r.estimate_poses, r.max_diff_s, r.evaluated.size(),
                     r.reference_interpolated ? ", reference interpolated" : "");
  out += fmt::format("span               {} .. {} s ({} s)\n", ns_text(r.span_first_ns), ns_text(r.span_last_ns),
                     v(static_cast<double>(r.span_last_ns - r.span_first_ns) * 1e-9, 3));
  out += fmt::format("path length        reference {} m, estimate {} m (ratio {})\n", v(r.path_length.reference_m, 3),
                     v(r.path_length.estimate_m, 3), v(r.path_length.ratio, 4));
  out += "\n";
  out += fmt::format("{:<22}{:>12}{:>12}{:>12}{:>12}{:>12}{:>9}\n", "ATE", "rmse", "mean", "median", "std", "max", "n");
  const auto row = [&](const std::string& name, const Stats& s, int d) {
    out += fmt::format("{:<22}{:>12}{:>12}{:>12}{:>12}{:>12}{:>9}\n", name, v(s.rmse, d), v(s.mean, d), v(s.median, d),
                       v(s.std, d), v(s.max, d), s.num_samples);
  };
  row("  trans [cm]",
      Stats{r.ate.trans.rmse * 100, r.ate.trans.mean * 100, r.ate.trans.median * 100, r.ate.trans.std * 100,
            r.ate.trans.min * 100, r.ate.trans.max * 100, r.ate.trans.num_samples},
      2);
  row("  rot [deg]", r.ate.rot, 3);
  out += "\n";
  out += fmt::format("{:<12}{:>9}{:>14}{:>14}{:>14}{:>16}\n", "relative", "n", "trans [m]", "trans [%]", "rot [deg]",
                     "rot [deg/m]");
  for (const RelativeError& rel : r.relative) {
    out += fmt::format("{:<12}{:>9}{:>14}{:>14}{:>14}{:>16}\n", fmt::format("  {} m", v(rel.length_m, 2)),
                       rel.trans.num_samples, v(rel.trans.rmse, 4), v(rel.trans_perc.rmse, 3), v(rel.rot.rmse, 3),
                       v(rel.rot_deg_per_m.rmse, 4));
  }
  out += "  (RMSE per sub-trajectory length)\n\n";
  out += fmt::format("paper figure       t {} %   R {} deg/m   (mean RMSE over {} lengths with samples)\n",
                     v(r.paper.t_pct, 3), v(r.paper.r_deg_per_m, 4), r.paper.lengths_used);
  out += fmt::format("{:<19}{} cm/s   {} deg/s   ({} pairs)\n", fmt::format("RPE {} s", v(r.rpe.delta_s, 0)),
                     v(r.rpe.trans_cm_per_s, 3), v(r.rpe.rot_deg_per_s, 3), r.rpe.num_pairs);
  out += fmt::format("ATE                {} cm\n", v(r.ate.trans.rmse * 100.0, 2));
  return out;
}

std::string format_aligned_tum(const EvaluationResult& r) {
  std::string out;
  out += "# esvo aligned estimate: T_world_ref (estimate through T_ref_cam, then aligned to the reference)\n";
  out += fmt::format("# alignment {} over {} poses: p_ref = s R p_est + t, s = {:.17g}\n",
                     config::enum_name(kAlignmentNames, r.alignment), r.transform.frames_used, r.transform.scale);
  out += "# t tx ty tz qx qy qz qw (t as in the estimate file)\n";
  auto z = [](double x) { return x == 0.0 ? 0.0 : x; };
  for (std::size_t k = 0; k < r.aligned_estimate.size(); ++k) {
    const SE3& T = r.aligned_estimate.poses[k];
    Eigen::Quaterniond q = T.so3().quaternion().normalized();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Vec3& p = T.translation();
    out += fmt::format("{} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}\n", ns_text(r.aligned_estimate.t_ns[k]),
                       z(p.x()), z(p.y()), z(p.z()), z(q.x()), z(q.y()), z(q.z()), z(q.w()));
  }
  return out;
}

void write_aligned_tum(const std::filesystem::path& path, const EvaluationResult& result) {
  io::write_file_atomic(path, format_aligned_tum(result));
}

}  // namespace esvo::eval

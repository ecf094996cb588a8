#pragma once
// Human-readable outputs of an evaluation: the table `eval` prints, and the aligned estimate as TUM.

#include <filesystem>
#include <string>

#include "esvo/eval/evaluate.hpp"

namespace esvo::eval {

// A readable multi-line summary: what was compared (alignment always stated), ATE, relative errors
// per length, the paper's figure, RPE 1 s, path lengths. `title` is printed first if not empty.
[[nodiscard]] std::string format_evaluation_table(const EvaluationResult& result, const std::string& title);

// result.aligned_estimate as TUM text: timestamps as written in the estimate (9 decimals, from the
// integer nanoseconds), positions and normalised quaternion (qw >= 0) with 9 decimals, after `#`
// header lines that state the frame and alignment.
[[nodiscard]] std::string format_aligned_tum(const EvaluationResult& result);

// Writes format_aligned_tum atomically.
void write_aligned_tum(const std::filesystem::path& path, const EvaluationResult& result);

}  // namespace esvo::eval

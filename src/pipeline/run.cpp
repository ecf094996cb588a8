#include "esvo/pipeline/run.hpp"

#include <fmt/format.h>

#include "esvo/common/error.hpp"
#include "esvo/config/run_config_json.hpp"
#include "esvo/io/atomic_file.hpp"

namespace esvo::pipeline {

RunSummary run_sequence(const config::RunConfig& config, const std::filesystem::path& output_dir,
                        ProgressSink* /*progress*/) {
  io::write_file_atomic(output_dir / "config.resolved.json", config::to_json_string(config));
  throw Error("run: the odometry core is not available in this build yet");
}

}  // namespace esvo::pipeline

#pragma once
// Runs esvo-cli for tests: in-process through run_command (stdout/stderr captured), or as the built
// binary through the shell (exit code and combined output).

#include <string>
#include <vector>

namespace esvo::test {

struct CliResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// In-process: esvo::cli::run_command with argv = {"esvo-cli", args...}.
[[nodiscard]] CliResult run_cli(const std::vector<std::string>& args);

// The built binary through /bin/sh (args are shell-quoted); stdout and stderr captured separately.
[[nodiscard]] CliResult run_cli_binary(const std::vector<std::string>& args);

}  // namespace esvo::test

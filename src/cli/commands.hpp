#pragma once
// The command table of esvo-cli. Each subcommand lives in its own cmd_<name>.cpp and provides one
// setup function that declares its options on a CLI11 sub-app and returns the action to run.
// Adding a subcommand = one file + one row in kCommands (commands.cpp).

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace esvo::cli {

// Exit codes of every subcommand (README "Exit codes").
inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;
inline constexpr int kExitUsage = 2;   // usage or config error
inline constexpr int kExitData = 3;    // input or data error
inline constexpr int kExitNoPose = 4;  // run finished without a valid pose

inline constexpr const char* kExitCodeHelp =
    "Exit codes: 0 success, 1 internal error, 2 usage or config error, 3 input or data error, "
    "4 the run finished without a valid pose.";

struct GlobalOptions {
  std::string log_level = "info";
  bool quiet = false;
};

using Action = std::function<int()>;

struct Command {
  const char* name;
  const char* summary;
  // Declares the options of `app` and returns the action that runs the command once parsed.
  Action (*setup)(CLI::App& app, const GlobalOptions& global);
};

[[nodiscard]] const std::vector<Command>& command_table();

// The whole CLI in-process: parses argv, configures logging, runs the command and maps exceptions
// to exit codes (tests call this directly).
[[nodiscard]] int run_command(int argc, const char* const* argv);

// Sets "<summary>\n\nExample:\n  <example>" as the description and the exit codes as footer.
void describe(CLI::App& app, const std::string& summary, const std::string& example);

// Progress sink to pass to library calls: a bar on stderr when stderr is a terminal and not --quiet,
// otherwise nothing.
class ProgressBar;

}  // namespace esvo::cli

#pragma once
// The one error hierarchy of the library. Library code throws these; only the CLI maps them to exit
// codes (see README "Exit codes"):
//   ConfigError -> 2 (usage or config error; carries every issue found, not just the first)
//   IoError     -> 3 (a file or dataset is missing, unreadable, corrupt or of the wrong layout)
//   DataError   -> 3 (the data itself is invalid: unsorted or out-of-range events, NaN, empty windows)
//   Error       -> 1 (anything else: an internal contract violation, see ESVO_CHECK)
// Per-estimate failures of the odometry are never exceptions: they are statuses that metrics count.

#include <stdexcept>
#include <string>
#include <vector>

namespace esvo {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One problem in a configuration: the JSON pointer of the field and what is wrong with it.
struct ConfigIssue {
  std::string pointer;  // e.g. "/estimation/ransac/iterations"
  std::string message;  // e.g. "= -5: violated constraint: iterations >= 1"
  bool operator==(const ConfigIssue&) const = default;
};

class ConfigError : public Error {
 public:
  // `source` names the file (or "--set", "command line") the issues were found in.
  ConfigError(std::string source, std::vector<ConfigIssue> issues);
  [[nodiscard]] const std::vector<ConfigIssue>& issues() const noexcept { return issues_; }
  [[nodiscard]] const std::string& source() const noexcept { return source_; }

 private:
  std::string source_;
  std::vector<ConfigIssue> issues_;
};

class IoError : public Error {
 public:
  using Error::Error;
};

class DataError : public Error {
 public:
  using Error::Error;
};

}  // namespace esvo

#include "esvo/common/error.hpp"

#include <fmt/format.h>

namespace esvo {
namespace {

std::string format_issues(const std::string& source, const std::vector<ConfigIssue>& issues) {
  std::string text =
      fmt::format("invalid config {} ({} problem{})", source, issues.size(), issues.size() == 1 ? "" : "s");
  for (const auto& issue : issues) {
    text += fmt::format("\n  {}{}{}", issue.pointer.empty() ? "/" : issue.pointer,
                        issue.message.starts_with("=") ? " " : ": ", issue.message);
  }
  return text;
}

}  // namespace

ConfigError::ConfigError(std::string source, std::vector<ConfigIssue> issues)
    : Error(format_issues(source, issues)), source_(std::move(source)), issues_(std::move(issues)) {}

}  // namespace esvo

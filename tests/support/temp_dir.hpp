#pragma once
// RAII temporary directory for tests: created unique under the system temp dir, removed on scope exit.

#include <filesystem>
#include <string>

namespace esvo::test {

class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "esvo_test");
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir();
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }
  [[nodiscard]] std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Reads a whole file into a string (empty if missing).
[[nodiscard]] std::string slurp(const std::filesystem::path& path);

}  // namespace esvo::test

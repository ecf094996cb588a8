#pragma once
// Atomic output files: content goes to a temporary file next to the target, which is flushed and then
// renamed over the target. A crash or an exception before commit() leaves no partial target file
// (the temporary is removed by the destructor).

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace esvo::io {

class AtomicFile {
 public:
  // Throws IoError if the temporary file cannot be created.
  explicit AtomicFile(std::filesystem::path target);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  [[nodiscard]] std::ostream& stream() noexcept { return out_; }
  // Flushes, closes and renames onto the target. Throws IoError on any failure.
  void commit();
  [[nodiscard]] const std::filesystem::path& target() const noexcept { return target_; }

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  std::ofstream out_;
  bool committed_ = false;
};

// Writes `content` to `target` atomically.
void write_file_atomic(const std::filesystem::path& target, std::string_view content);

// Reads a whole file; throws IoError naming the path if it cannot be read.
[[nodiscard]] std::string read_file(const std::filesystem::path& path);

}  // namespace esvo::io

#pragma once
// The real data the tests read (tests/data/, each folder's README names its source and licence).
// Large text tables are stored gzip-compressed (`<name>.gz`); data_path() hands the tests plain files.

#include <filesystem>
#include <string>

namespace esvo::test {

// Path of `relative` (a file or a folder) under tests/data/. A file stored as `<relative>.gz`, or a
// folder holding .gz files, is unpacked once into the test data cache of the build tree and that copy is
// returned; plain files are returned in place. Throws std::runtime_error naming the path when it is
// in neither form.
[[nodiscard]] std::filesystem::path data_path(const std::string& relative);

}  // namespace esvo::test

#pragma once
// Tool version (CMake project version) and `git describe` of the source tree at configure time.

#include <string_view>

namespace esvo {

[[nodiscard]] std::string_view version() noexcept;
[[nodiscard]] std::string_view git_describe() noexcept;

}  // namespace esvo

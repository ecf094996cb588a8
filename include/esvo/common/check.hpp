#pragma once
// Contract checks that stay enabled in Release. A failed check throws esvo::Error with file:line
// (exit code 1 in the CLI): it marks a bug or a violated precondition, never bad user input, which
// gets ConfigError / IoError / DataError with a message naming the field or file.
//
//   ESVO_CHECK(x < width) << "x=" << x;         // cheap checks, always on
//   ESVO_DCHECK(idx < size);                    // hot loops, debug builds only

#include <sstream>
#include <string>

#include "esvo/common/error.hpp"

namespace esvo::detail {

class CheckFailure {
 public:
  CheckFailure(const char* file, int line, const char* condition) {
    stream_ << file << ":" << line << ": check failed: " << condition << " ";
  }
  CheckFailure(const CheckFailure&) = delete;
  CheckFailure& operator=(const CheckFailure&) = delete;
  [[noreturn]] ~CheckFailure() noexcept(false) { throw Error(stream_.str()); }
  template <typename T>
  CheckFailure& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }

 private:
  std::ostringstream stream_;
};

}  // namespace esvo::detail

#define ESVO_CHECK(cond) \
  if (cond) {            \
  } else                 \
    ::esvo::detail::CheckFailure(__FILE__, __LINE__, #cond)

#ifdef NDEBUG
#define ESVO_DCHECK(cond) \
  if (true) {             \
  } else                  \
    ::esvo::detail::CheckFailure(__FILE__, __LINE__, #cond)
#else
#define ESVO_DCHECK(cond) ESVO_CHECK(cond)
#endif

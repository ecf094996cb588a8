#pragma once
// Number of members of an aggregate, at compile time (brace-initialisation probing). Used by the
// config tests to prove that every member of every config struct is visited by its visit_fields().

#include <cstddef>

namespace esvo::config::detail {

struct AnyValue {
  template <typename T>
  operator T() const;  // NOLINT(google-explicit-constructor): never defined, only used in unevaluated context
};

template <typename T, typename... Args>
consteval std::size_t aggregate_field_count() {
  if constexpr (requires { T{Args{}..., AnyValue{}}; }) {
    return aggregate_field_count<T, Args..., AnyValue>();
  } else {
    return sizeof...(Args);
  }
}

}  // namespace esvo::config::detail

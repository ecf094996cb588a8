#pragma once
// Field descriptions shared by every config struct.
//
// Each config struct S lists its fields exactly once, in a free function
//
//   template <class V> void visit_fields(V& v, S& s) {
//     v.field("filter_us", s.filter_us, "Arc* filter kappa [µs]", at_least<std::int64_t>(0));
//     v.enumeration("policy", s.policy, kPolicyNames, "what a failed estimate does");
//     v.object("ransac", s.ransac, "RANSAC around the pose solver");
//   }
//
// and every visitor (JSON parser, JSON writer, field counter, documentation printer) walks that one
// list, so parser, serializer, golden defaults file and docs cannot disagree. A test compares the
// number of visited fields with the number of members of each aggregate (io/field_count.hpp), so
// a member added to a struct but not to its visit_fields fails the build's tests.
// It lives in common/ (no JSON dependency) so that every module declares its own config struct without
// including config/, which only assembles them; the names stay in namespace esvo::config.

#include <fmt/format.h>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "esvo/common/error.hpp"

namespace esvo::config {

// A constraint on a value: `ok` decides, `text` is printed after "violated constraint: ".
template <typename T>
struct Constraint {
  std::function<bool(const T&)> ok;
  std::string text;
};

template <typename T>
Constraint<T> at_least(T lo) {
  return {[lo](const T& v) { return v >= lo; }, fmt::format(">= {}", lo)};
}
template <typename T>
Constraint<T> greater_than(T lo) {
  return {[lo](const T& v) { return v > lo; }, fmt::format("> {}", lo)};
}
template <typename T>
Constraint<T> at_most(T hi) {
  return {[hi](const T& v) { return v <= hi; }, fmt::format("<= {}", hi)};
}
template <typename T>
Constraint<T> in_range(T lo, T hi) {
  return {[lo, hi](const T& v) { return v >= lo && v <= hi; }, fmt::format("in [{}, {}]", lo, hi)};
}

// A cross-field rule broken, worded as a field constraint: "<pointer>: = <value>: violated
// constraint: <rule>". Each config struct's check() returns these, pointers relative to the struct.
template <typename T>
[[nodiscard]] ConfigIssue violated(std::string pointer, const T& value, std::string_view rule) {
  return {std::move(pointer), fmt::format("= {}: violated constraint: {}", value, rule)};
}

// `issues` with `prefix` (the struct's own pointer) put before each pointer.
[[nodiscard]] inline std::vector<ConfigIssue> prefixed(std::string_view prefix, std::vector<ConfigIssue> issues) {
  for (ConfigIssue& i : issues) i.pointer = std::string(prefix) + i.pointer;
  return issues;
}

// Names of an enum's values as they appear in JSON.
template <typename E, std::size_t N>
using EnumNames = std::array<std::pair<std::string_view, E>, N>;

template <typename E, std::size_t N>
[[nodiscard]] std::string_view enum_name(const EnumNames<E, N>& names, E value) {
  for (const auto& [name, v] : names) {
    if (v == value) return name;
  }
  return "?";
}

}  // namespace esvo::config

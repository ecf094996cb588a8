#pragma once
// The visitors that turn visit_fields() lists into strict JSON parsing, JSON serialisation, field
// counting and documentation. Any config struct with a visit_fields() overload works with them
// (run config, simulator options, ...).
//
// Parsing is strict and reports *all* problems at once: unknown keys (with a did-you-mean hint),
// wrong types, out-of-range values, unknown enum names; each names its JSON pointer.

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "esvo/common/error.hpp"
#include "esvo/common/visit.hpp"
#include "esvo/io/field_count.hpp"

namespace esvo::config {

using Json = nlohmann::json;
using OrderedJson = nlohmann::ordered_json;

// The closest of `candidates` to `key` by edit distance, or "" if none is close.
[[nodiscard]] std::string did_you_mean(const std::string& key, const std::vector<std::string>& candidates);
// A short JSON rendering of a value for messages (strings quoted, long values cut).
[[nodiscard]] std::string short_dump(const Json& value);

class JsonParseVisitor {
 public:
  JsonParseVisitor(const Json& object, std::string pointer, std::vector<ConfigIssue>* issues)
      : object_(object), pointer_(std::move(pointer)), issues_(issues) {}

  template <typename T>
  void field(const char* name, T& value, const char* /*doc*/) {
    field_impl<T>(name, value, nullptr);
  }
  template <typename T>
  void field(const char* name, T& value, const char* /*doc*/, const Constraint<T>& constraint) {
    field_impl<T>(name, value, &constraint);
  }

  template <typename E, std::size_t N>
  void enumeration(const char* name, E& value, const EnumNames<E, N>& names, const char* /*doc*/) {
    known_.emplace_back(name);
    const Json* j = find(name);
    if (j == nullptr) return;
    std::string allowed;
    for (const auto& [n, v] : names) allowed += (allowed.empty() ? "\"" : ", \"") + std::string(n) + "\"";
    if (j->is_string()) {
      const auto& s = j->get_ref<const std::string&>();
      for (const auto& [n, v] : names) {
        if (s == n) {
          value = v;
          return;
        }
      }
    }
    add_issue(name, "= " + short_dump(*j) + ": must be one of " + allowed);
  }

  template <typename S>
  void object(const char* name, S& sub, const char* /*doc*/) {
    known_.emplace_back(name);
    const Json* j = find(name);
    if (j == nullptr) return;
    if (!j->is_object()) {
      add_issue(name, "= " + short_dump(*j) + ": expected an object");
      return;
    }
    JsonParseVisitor child(*j, pointer_ + "/" + name, issues_);
    visit_fields(child, sub);
    child.finish();
  }

  // Reports every key of the object that no field consumed.
  void finish();

 private:
  const Json* find(const char* name) const {
    const auto it = object_.find(name);
    return it == object_.end() ? nullptr : &*it;
  }
  void add_issue(const std::string& name, std::string message) {
    issues_->push_back({pointer_ + "/" + name, std::move(message)});
  }

  template <typename T>
  void field_impl(const char* name, T& value, const Constraint<T>* constraint) {
    known_.emplace_back(name);
    const Json* j = find(name);
    if (j == nullptr) return;
    T parsed{};
    if (!convert(*j, &parsed, name)) return;
    if (constraint != nullptr && !constraint->ok(parsed)) {
      add_issue(name, "= " + short_dump(*j) + ": violated constraint: " + name + " " + constraint->text);
      return;
    }
    value = std::move(parsed);
  }

  template <typename T>
  bool convert(const Json& j, T* out, const char* name) {
    if constexpr (std::is_same_v<T, bool>) {
      if (j.is_boolean()) {
        *out = j.get<bool>();
        return true;
      }
      add_issue(name, "= " + short_dump(j) + ": expected a boolean (true or false)");
      return false;
    } else if constexpr (std::is_integral_v<T>) {
      if (j.is_number_integer()) {
        if constexpr (std::is_unsigned_v<T>) {
          if (j.is_number_unsigned() && j.get<std::uint64_t>() <= std::numeric_limits<T>::max()) {
            *out = static_cast<T>(j.get<std::uint64_t>());
            return true;
          }
          add_issue(name, "= " + short_dump(j) + ": expected a non-negative integer");
          return false;
        } else {
          const bool fits = j.is_number_unsigned()
                                ? j.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())
                                : (j.get<std::int64_t>() >= std::numeric_limits<T>::min() &&
                                   j.get<std::int64_t>() <= std::numeric_limits<T>::max());
          if (fits) {
            *out = static_cast<T>(j.get<std::int64_t>());
            return true;
          }
          add_issue(name, "= " + short_dump(j) + ": integer out of range for this field");
          return false;
        }
      }
      add_issue(name, "= " + short_dump(j) + ": expected an integer");
      return false;
    } else if constexpr (std::is_floating_point_v<T>) {
      if (j.is_number()) {
        *out = j.get<T>();
        return true;
      }
      add_issue(name, "= " + short_dump(j) + ": expected a number");
      return false;
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (j.is_string()) {
        *out = j.get<std::string>();
        return true;
      }
      add_issue(name, "= " + short_dump(j) + ": expected a string");
      return false;
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      if (j.is_array()) {
        out->clear();
        for (const auto& e : j) {
          if (!e.is_number()) {
            add_issue(name, "= " + short_dump(j) + ": expected an array of numbers");
            return false;
          }
          out->push_back(e.get<double>());
        }
        return true;
      }
      add_issue(name, "= " + short_dump(j) + ": expected an array of numbers");
      return false;
    } else {
      static_assert(sizeof(T) == 0, "unsupported config field type");
    }
  }

  const Json& object_;
  std::string pointer_;
  std::vector<ConfigIssue>* issues_;
  std::vector<std::string> known_;
};

class JsonWriteVisitor {
 public:
  explicit JsonWriteVisitor(OrderedJson* out) : out_(out) {}

  template <typename T, typename... C>
  void field(const char* name, T& value, const char* /*doc*/, const C&... /*constraint*/) {
    (*out_)[name] = value;
  }
  template <typename E, std::size_t N>
  void enumeration(const char* name, E& value, const EnumNames<E, N>& names, const char* /*doc*/) {
    (*out_)[name] = std::string(enum_name(names, value));
  }
  template <typename S>
  void object(const char* name, S& sub, const char* /*doc*/) {
    OrderedJson child = OrderedJson::object();
    JsonWriteVisitor v(&child);
    visit_fields(v, sub);
    (*out_)[name] = std::move(child);
  }

 private:
  OrderedJson* out_;
};

// Checks that every member of every (nested) config struct is visited exactly once.
class FieldCountVisitor {
 public:
  template <typename T, typename... C>
  void field(const char* /*name*/, T& /*value*/, const char* /*doc*/, const C&... /*constraint*/) {
    ++visited_;
  }
  template <typename E, std::size_t N>
  void enumeration(const char* /*name*/, E& /*value*/, const EnumNames<E, N>& /*names*/, const char* /*doc*/) {
    ++visited_;
  }
  template <typename S>
  void object(const char* name, S& sub, const char* /*doc*/) {
    ++visited_;
    FieldCountVisitor child;
    visit_fields(child, sub);
    constexpr std::size_t members = detail::aggregate_field_count<S>();
    if (child.visited_ != members) {
      mismatches_.push_back(std::string(name) + ": " + std::to_string(members) + " members, " +
                            std::to_string(child.visited_) + " visited");
    }
    for (auto& m : child.mismatches_) mismatches_.push_back(std::string(name) + "/" + m);
  }
  [[nodiscard]] std::size_t visited() const noexcept { return visited_; }
  [[nodiscard]] const std::vector<std::string>& mismatches() const noexcept { return mismatches_; }

 private:
  std::size_t visited_ = 0;
  std::vector<std::string> mismatches_;
};

// Lists every field as "pointer  type  default  doc" lines (README config reference, `validate --describe`).
class DescribeVisitor {
 public:
  explicit DescribeVisitor(std::string pointer = "") : pointer_(std::move(pointer)) {}
  template <typename T, typename... C>
  void field(const char* name, T& value, const char* doc, const C&... constraint) {
    std::string text;
    ((text = constraint.text), ...);
    add(name, Json(value).dump(), doc, text);
  }
  template <typename E, std::size_t N>
  void enumeration(const char* name, E& value, const EnumNames<E, N>& names, const char* doc) {
    std::string allowed;
    for (const auto& [n, v] : names) allowed += (allowed.empty() ? "" : "|") + std::string(n);
    add(name, "\"" + std::string(enum_name(names, value)) + "\"", doc, allowed);
  }
  template <typename S>
  void object(const char* name, S& sub, const char* /*doc*/) {
    DescribeVisitor child(pointer_ + "/" + name);
    visit_fields(child, sub);
    rows_.insert(rows_.end(), child.rows_.begin(), child.rows_.end());
  }
  struct Row {
    std::string pointer, default_value, doc, constraint;
  };
  [[nodiscard]] const std::vector<Row>& rows() const noexcept { return rows_; }

 private:
  void add(const char* name, std::string def, const char* doc, std::string constraint) {
    rows_.push_back({pointer_ + "/" + name, std::move(def), doc, std::move(constraint)});
  }
  std::string pointer_;
  std::vector<Row> rows_;
};

// Parses any visitable struct from a JSON object; throws ConfigError with every issue.
template <typename S>
[[nodiscard]] S parse_struct(const Json& j, const std::string& source) {
  S s{};
  std::vector<ConfigIssue> issues;
  if (!j.is_object()) {
    issues.push_back({"", "expected a JSON object at the top level"});
    throw ConfigError(source, issues);
  }
  JsonParseVisitor v(j, "", &issues);
  visit_fields(v, s);
  v.finish();
  if (!issues.empty()) throw ConfigError(source, issues);
  return s;
}

template <typename S>
[[nodiscard]] OrderedJson struct_to_json(const S& s) {
  OrderedJson out = OrderedJson::object();
  S copy = s;
  JsonWriteVisitor v(&out);
  visit_fields(v, copy);
  return out;
}

}  // namespace esvo::config

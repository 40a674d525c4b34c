#pragma once
/// A small JSON value for the command line's `--json` output. Numbers are written
/// with up to 17 significant digits; NaN and infinities become null.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace tofarm::common {

class Json {
 public:
  using Array = std::vector<Json>;
  /// Keys keep their insertion order.
  using Object = std::vector<std::pair<std::string, Json>>;

  Json() : value_(nullptr) {}
  Json(std::nullptr_t) : value_(nullptr) {}
  Json(bool b) : value_(b) {}
  Json(int v) : value_(static_cast<double>(v)) {}
  Json(long v) : value_(static_cast<double>(v)) {}
  Json(long long v) : value_(static_cast<double>(v)) {}
  Json(unsigned v) : value_(static_cast<double>(v)) {}
  Json(unsigned long v) : value_(static_cast<double>(v)) {}
  Json(double v) : value_(v) {}
  Json(const char* s) : value_(std::string(s)) {}
  Json(std::string s) : value_(std::move(s)) {}
  Json(Array a) : value_(std::move(a)) {}
  Json(Object o) : value_(std::move(o)) {}
  template <typename T>
  Json(const std::optional<T>& v) : Json(v ? Json(*v) : Json(nullptr)) {}

  static Json MakeObject() { return Json(Object{}); }
  static Json MakeArray() { return Json(Array{}); }
  /// An array of numbers.
  template <typename It>
  static Json Numbers(It begin, It end) {
    Array a;
    for (; begin != end; ++begin) a.emplace_back(static_cast<double>(*begin));
    return Json(std::move(a));
  }

  /// Adds (or replaces) a key of an object; returns *this for chaining.
  Json& Set(const std::string& key, Json value);
  /// Appends to an array.
  Json& Push(Json value);

  /// Serialises; `indent` > 0 pretty-prints with that many spaces.
  std::string Dump(int indent = 0) const;

 private:
  void DumpTo(std::string& out, int indent, int depth) const;
  std::variant<std::nullptr_t, bool, double, std::string, Array, Object> value_;
};

}  // namespace tofarm::common

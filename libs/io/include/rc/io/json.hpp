#pragma once
// The one small JSON writer of the project: the experiments, the benches and the tools build their
// results as a Json value (objects keep the order keys were set in) and write it with dump() or
// writeJsonFile(). Numbers are written so they read back as the same double (shortest form that
// round-trips), or with a stated precision where a figure has one (Json::fixed, Json::sig);
// non-finite numbers become null, since JSON has no NaN. Strings are escaped per RFC 8259.
//
//   rc::io::Json j = rc::io::Json::object();
//   j.set("fraction_correct", 0.9925).set("seed", 1).set("note", "shipped config");
//   j["pixel_error_px"] = rc::io::Json::fixed(0.0831, 3);
//   j["per_frame"] = rc::io::Json::array({1.5, 2.0});
//   rc::io::writeJsonFile("out/experiments/board.json", j);
#include <initializer_list>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace rc::io {

class Json {
 public:
  enum class Kind { Null, Bool, Number, String, Array, Object };

  Json() = default;  // null
  Json(std::nullptr_t) {}
  Json(bool b) : kind_(Kind::Bool), text_(b ? "true" : "false") {}
  Json(double x);
  Json(float x) : Json(double(x)) {}
  template <typename I, typename = std::enable_if_t<std::is_integral_v<I> && !std::is_same_v<I, bool>>>
  Json(I i) : kind_(Kind::Number), text_(std::to_string(i)) {}
  Json(const char* s) : Json(std::string(s)) {}
  Json(std::string s) : kind_(Kind::String), text_(std::move(s)) {}
  template <typename T>
  Json(const std::vector<T>& v) : kind_(Kind::Array) {
    for (const auto& x : v) items_.emplace_back(x);
  }

  static Json object() { return Json(Kind::Object); }
  static Json array() { return Json(Kind::Array); }
  static Json array(std::initializer_list<Json> items);
  // x with `decimals` digits after the point ("%.*f"); a figure whose precision is stated.
  static Json fixed(double x, int decimals);
  // x with `digits` significant digits ("%.*g").
  static Json sig(double x, int digits);

  Kind kind() const { return kind_; }
  bool isObject() const { return kind_ == Kind::Object; }
  bool isArray() const { return kind_ == Kind::Array; }

  // Object: sets key (replacing its value in place, or appending it). A null value becomes an
  // object first. Throws std::logic_error on any other kind.
  Json& set(const std::string& key, Json value);
  Json& operator[](const std::string& key);
  bool contains(const std::string& key) const;
  // Array: appends. A null value becomes an array first.
  Json& push(Json value);
  size_t size() const { return kind_ == Kind::Object ? keys_.size() : items_.size(); }

  // Two-space indent; arrays holding only numbers, bools and nulls on one line; indent < 0 writes
  // everything on one line.
  std::string dump(int indent = 2) const;

 private:
  explicit Json(Kind k) : kind_(k) {}
  void write(std::string& out, int indent, int depth) const;

  Kind kind_ = Kind::Null;
  std::string text_;                // Bool, Number: the literal; String: the raw text
  std::vector<Json> items_;         // Array items, or Object values (in key order)
  std::vector<std::string> keys_;   // Object keys, in the order set
};

// `s` as a JSON string literal, with its quotes.
std::string jsonQuote(const std::string& s);

// Writes j.dump() and a newline to `path` through a temporary file renamed into place, so a reader
// never sees half a file; creates the parent folder. Throws std::runtime_error naming the path.
void writeJsonFile(const std::string& path, const Json& j);

}  // namespace rc::io

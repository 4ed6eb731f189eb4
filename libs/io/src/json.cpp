#include "rc/io/json.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace rc::io {

namespace {

std::string formatted(const char* fmt, int n, double x) {
  char b[64];
  std::snprintf(b, sizeof b, fmt, n, x);
  return b;
}

bool scalarsOnly(const std::vector<Json>& items) {
  for (const auto& i : items)
    if (i.kind() == Json::Kind::Array || i.kind() == Json::Kind::Object || i.kind() == Json::Kind::String)
      return false;
  return true;
}

}  // namespace

Json::Json(double x) {
  if (!std::isfinite(x)) return;  // null
  kind_ = Kind::Number;
  // The shortest of %.15g .. %.17g that reads back as x.
  for (int p = 15; p <= 17; ++p) {
    text_ = formatted("%.*g", p, x);
    if (std::strtod(text_.c_str(), nullptr) == x) break;
  }
}

Json Json::array(std::initializer_list<Json> items) {
  Json j(Kind::Array);
  j.items_.assign(items.begin(), items.end());
  return j;
}

Json Json::fixed(double x, int decimals) {
  if (!std::isfinite(x)) return Json();
  Json j(Kind::Number);
  j.text_ = formatted("%.*f", decimals, x);
  if (j.text_[0] == '-' && j.text_.find_first_not_of("-0.") == std::string::npos) j.text_.erase(0, 1);  // no "-0.00"
  return j;
}

Json Json::sig(double x, int digits) {
  if (!std::isfinite(x)) return Json();
  Json j(Kind::Number);
  j.text_ = formatted("%.*g", digits, x);
  return j;
}

Json& Json::set(const std::string& key, Json value) {
  (*this)[key] = std::move(value);
  return *this;
}

Json& Json::operator[](const std::string& key) {
  if (kind_ == Kind::Null) kind_ = Kind::Object;
  if (kind_ != Kind::Object) throw std::logic_error("rc::io::Json: key '" + key + "' set on a value that is not an object");
  for (size_t i = 0; i < keys_.size(); ++i)
    if (keys_[i] == key) return items_[i];
  keys_.push_back(key);
  items_.emplace_back();
  return items_.back();
}

bool Json::contains(const std::string& key) const {
  for (const auto& k : keys_)
    if (k == key) return true;
  return false;
}

Json& Json::push(Json value) {
  if (kind_ == Kind::Null) kind_ = Kind::Array;
  if (kind_ != Kind::Array) throw std::logic_error("rc::io::Json: push on a value that is not an array");
  items_.push_back(std::move(value));
  return *this;
}

std::string jsonQuote(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      default:
        if (c < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          out += b;
        } else {
          out += char(c);  // UTF-8 passes through
        }
    }
  }
  return out + "\"";
}

void Json::write(std::string& out, int indent, int depth) const {
  switch (kind_) {
    case Kind::Null: out += "null"; return;
    case Kind::Bool:
    case Kind::Number: out += text_; return;
    case Kind::String: out += jsonQuote(text_); return;
    case Kind::Array:
    case Kind::Object: break;
  }
  const bool obj = kind_ == Kind::Object;
  const char open = obj ? '{' : '[', close = obj ? '}' : ']';
  if (items_.empty()) {
    out += open;
    out += close;
    return;
  }
  const bool flat = indent < 0 || (!obj && scalarsOnly(items_));
  const std::string pad = flat ? "" : std::string(size_t(indent) * (depth + 1), ' ');
  out += open;
  for (size_t i = 0; i < items_.size(); ++i) {
    if (i) out += flat ? ", " : ",";
    if (!flat) out += "\n" + pad;
    if (obj) out += jsonQuote(keys_[i]) + ": ";
    items_[i].write(out, indent, depth + 1);
  }
  if (!flat) out += "\n" + std::string(size_t(indent) * depth, ' ');
  out += close;
}

std::string Json::dump(int indent) const {
  std::string out;
  write(out, indent, 0);
  return out;
}

void writeJsonFile(const std::string& path, const Json& j) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  std::error_code ec;
  if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write " + tmp.string() + " (is its folder writable?)");
    f << j.dump() << "\n";
    f.flush();
    if (!f) throw std::runtime_error("writing " + tmp.string() + " failed (disk full?)");
  }
  fs::rename(tmp, p, ec);
  if (ec) throw std::runtime_error("cannot move " + tmp.string() + " to " + path + ": " + ec.message());
}

}  // namespace rc::io

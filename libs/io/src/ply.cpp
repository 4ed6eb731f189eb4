#include <rc/io/cloud.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace rc::io {

std::vector<float>& Cloud::property(const std::string& name) {
  for (size_t i = 0; i < float_names.size(); ++i)
    if (float_names[i] == name) return float_values[i];
  float_names.push_back(name);
  float_values.emplace_back(x.size(), 0.0f);
  return float_values.back();
}

const std::vector<float>* Cloud::find(const std::string& name) const {
  for (size_t i = 0; i < float_names.size(); ++i)
    if (float_names[i] == name) return &float_values[i];
  return nullptr;
}

void Cloud::validate() const {
  const size_t n = x.size();
  if (y.size() != n || z.size() != n) throw CloudError("cloud: x, y and z differ in length");
  for (size_t i = 0; i < float_values.size(); ++i)
    if (float_values[i].size() != n) throw CloudError("cloud: property '" + float_names[i] + "' has the wrong length");
  const bool rgb = !red.empty() || !green.empty() || !blue.empty();
  if (rgb && (red.size() != n || green.size() != n || blue.size() != n))
    throw CloudError("cloud: colour columns have the wrong length");
}

void writePly(const std::string& path, const Cloud& c, bool binary) {
  c.validate();
  std::ofstream out(path, std::ios::binary);
  if (!out) throw CloudError("cannot write '" + path + "': " + std::strerror(errno));
  const bool rgb = !c.red.empty();
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\n";
  // One "comment" header line per line of c.comment.
  if (!c.comment.empty()) {
    std::istringstream cs(c.comment);
    for (std::string l; std::getline(cs, l);) out << "comment " << l << "\n";
  }
  out << "element vertex " << c.size() << "\n";
  out << "property float x\nproperty float y\nproperty float z\n";
  if (rgb) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (auto& n : c.float_names) out << "property float " << n << "\n";
  out << "end_header\n";
  const size_t stride = 12 + (rgb ? 3 : 0) + 4 * c.float_names.size();
  if (binary) {
    std::vector<char> buf;
    const size_t chunk = 65536;
    for (size_t i0 = 0; i0 < c.size(); i0 += chunk) {
      const size_t i1 = std::min(c.size(), i0 + chunk);
      buf.resize((i1 - i0) * stride);
      char* p = buf.data();
      for (size_t i = i0; i < i1; ++i) {
        std::memcpy(p, &c.x[i], 4);
        std::memcpy(p + 4, &c.y[i], 4);
        std::memcpy(p + 8, &c.z[i], 4);
        p += 12;
        if (rgb) {
          *p++ = char(c.red[i]);
          *p++ = char(c.green[i]);
          *p++ = char(c.blue[i]);
        }
        for (auto& col : c.float_values) {
          std::memcpy(p, &col[i], 4);
          p += 4;
        }
      }
      out.write(buf.data(), std::streamsize(buf.size()));
    }
  } else {
    out.precision(9);
    for (size_t i = 0; i < c.size(); ++i) {
      out << c.x[i] << ' ' << c.y[i] << ' ' << c.z[i];
      if (rgb) out << ' ' << int(c.red[i]) << ' ' << int(c.green[i]) << ' ' << int(c.blue[i]);
      for (auto& col : c.float_values) out << ' ' << col[i];
      out << '\n';
    }
  }
  if (!out) throw CloudError("writing '" + path + "' failed: " + std::strerror(errno));
}

namespace {

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64 };

bool typeFromName(const std::string& s, Type& t) {
  static const std::pair<const char*, Type> names[] = {
      {"char", Type::I8},    {"int8", Type::I8},    {"uchar", Type::U8},   {"uint8", Type::U8},
      {"short", Type::I16},  {"int16", Type::I16},  {"ushort", Type::U16}, {"uint16", Type::U16},
      {"int", Type::I32},    {"int32", Type::I32},  {"uint", Type::U32},   {"uint32", Type::U32},
      {"float", Type::F32},  {"float32", Type::F32}, {"double", Type::F64}, {"float64", Type::F64}};
  for (auto& [n, ty] : names)
    if (s == n) {
      t = ty;
      return true;
    }
  return false;
}

size_t typeSize(Type t) {
  switch (t) {
    case Type::I8: case Type::U8: return 1;
    case Type::I16: case Type::U16: return 2;
    case Type::I32: case Type::U32: case Type::F32: return 4;
    case Type::F64: return 8;
  }
  return 0;
}

double readBinary(const char* p, Type t, bool swap) {
  char b[8];
  const size_t n = typeSize(t);
  std::memcpy(b, p, n);
  if (swap) std::reverse(b, b + n);
  switch (t) {
    case Type::I8: { int8_t v; std::memcpy(&v, b, 1); return v; }
    case Type::U8: { uint8_t v; std::memcpy(&v, b, 1); return v; }
    case Type::I16: { int16_t v; std::memcpy(&v, b, 2); return v; }
    case Type::U16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
    case Type::I32: { int32_t v; std::memcpy(&v, b, 4); return v; }
    case Type::U32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
    case Type::F32: { float v; std::memcpy(&v, b, 4); return v; }
    case Type::F64: { double v; std::memcpy(&v, b, 8); return v; }
  }
  return 0;
}

// One ASCII number; unlike operator>>, accepts the nan and inf that the writer prints.
bool readAscii(std::istream& in, double& x) {
  std::string tok;
  if (!(in >> tok)) return false;
  char* end = nullptr;
  x = std::strtod(tok.c_str(), &end);
  return end == tok.c_str() + tok.size();
}

uint8_t toByte(double v) { return std::isnan(v) ? 0 : uint8_t(std::clamp(v, 0.0, 255.0)); }

struct Property {
  std::string name;
  Type type = Type::F32;
  bool list = false;
  Type count_type = Type::U8;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
};

}  // namespace

Cloud readPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CloudError("cannot open '" + path + "': " + std::strerror(errno));
  auto fail = [&](const std::string& why) { throw CloudError("'" + path + "' is not a readable PLY file: " + why); };
  std::string line;
  if (!std::getline(in, line) || (line != "ply" && line != "ply\r")) fail("it does not start with 'ply'");
  std::string format;
  std::vector<Element> elements;
  std::string comments;
  for (int guard = 0;; ++guard) {
    if (guard > 10000 || !std::getline(in, line)) fail("the header has no end_header");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "end_header") break;
    if (word == "comment") {
      const std::string text = line.size() > 8 ? line.substr(8) : std::string();
      comments += (comments.empty() ? "" : "\n") + text;
    } else if (word == "format") {
      ls >> format;
    } else if (word == "element") {
      Element e;
      if (!(ls >> e.name >> e.count)) fail("bad element line '" + line + "'");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) fail("a property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        if (!(ls >> ct >> it >> p.name) || !typeFromName(ct, p.count_type) || !typeFromName(it, p.type))
          fail("bad list property '" + line + "'");
        p.list = true;
      } else if (!typeFromName(t, p.type) || !(ls >> p.name)) {
        fail("bad property '" + line + "'");
      }
      elements.back().props.push_back(p);
    }
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    fail("unknown format '" + format + "'");
  const bool ascii = format == "ascii";
  const bool swap = format == "binary_big_endian";
  // Bytes left after the header: no element can hold more items than that (each takes >= 1).
  const std::streampos data_start = in.tellg();
  in.seekg(0, std::ios::end);
  const uint64_t data_bytes = uint64_t(std::max<std::streamoff>(0, in.tellg() - data_start));
  in.seekg(data_start);
  Cloud c;
  c.comment = comments;
  for (const Element& e : elements) {
    const bool vertex = e.name == "vertex";
    if (e.props.empty()) {
      if (vertex) fail("the vertices have no x, y and z");
      continue;  // an element without properties occupies no bytes
    }
    int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1;
    std::vector<int> extra_index(e.props.size(), -1);
    if (vertex) {
      if (e.count > (uint64_t(1) << 31)) fail("too many vertices (" + std::to_string(e.count) + ")");
      // Colour is red/green/blue (or r/g/b as uchar), all three; otherwise such columns are data
      // (e.g. a float "r" for range).
      auto colour = [&](const Property& p, const char* lng, const char* shrt) {
        return !p.list && (p.name == lng || (p.name == shrt && p.type == Type::U8));
      };
      for (size_t k = 0; k < e.props.size(); ++k) {
        if (colour(e.props[k], "red", "r")) ir = int(k);
        else if (colour(e.props[k], "green", "g")) ig = int(k);
        else if (colour(e.props[k], "blue", "b")) ib = int(k);
      }
      if (ir < 0 || ig < 0 || ib < 0) ir = ig = ib = -1;
      for (size_t k = 0; k < e.props.size(); ++k) {
        const auto& n = e.props[k].name;
        if (e.props[k].list || int(k) == ir || int(k) == ig || int(k) == ib) continue;
        if (n == "x") ix = int(k);
        else if (n == "y") iy = int(k);
        else if (n == "z") iz = int(k);
        else {
          extra_index[k] = int(c.float_names.size());
          c.float_names.push_back(n);
          c.float_values.emplace_back();
        }
      }
      if (ix < 0 || iy < 0 || iz < 0) fail("the vertices have no x, y and z");
      // A corrupt count must end in "truncated", not in reserving gigabytes.
      const size_t reserve = size_t(std::min<uint64_t>(e.count, data_bytes));
      c.x.reserve(reserve);
      c.y.reserve(reserve);
      c.z.reserve(reserve);
      for (auto& col : c.float_values) col.reserve(reserve);
    }
    const bool rgb = vertex && ir >= 0 && ig >= 0 && ib >= 0;
    std::vector<double> v(e.props.size());
    std::vector<char> buf;
    for (uint64_t i = 0; i < e.count; ++i) {
      for (size_t k = 0; k < e.props.size(); ++k) {
        const Property& p = e.props[k];
        if (ascii) {
          double x;
          if (p.list) {
            if (!readAscii(in, x) || !(x >= 0 && x <= 1e6)) fail("bad list count in element " + e.name);
            for (int j = 0; j < int(x); ++j) {
              double dummy;
              if (!readAscii(in, dummy)) fail("truncated list in element " + e.name);
            }
            continue;
          }
          if (!readAscii(in, x)) fail("truncated or non-numeric data in element " + e.name + " at item " + std::to_string(i));
          v[k] = x;
        } else {
          char b[8];
          if (p.list) {
            if (!in.read(b, std::streamsize(typeSize(p.count_type)))) fail("truncated data in element " + e.name);
            const double n = readBinary(b, p.count_type, swap);
            if (!(n >= 0 && n <= 1e6)) fail("bad list count in element " + e.name);
            buf.resize(size_t(n) * typeSize(p.type));
            if (!in.read(buf.data(), std::streamsize(buf.size()))) fail("truncated data in element " + e.name);
            continue;
          }
          if (!in.read(b, std::streamsize(typeSize(p.type))))
            fail("truncated data in element " + e.name + " at item " + std::to_string(i) + " of " + std::to_string(e.count));
          v[k] = readBinary(b, p.type, swap);
        }
      }
      if (!vertex) continue;
      c.x.push_back(float(v[ix]));
      c.y.push_back(float(v[iy]));
      c.z.push_back(float(v[iz]));
      if (rgb) {
        c.red.push_back(toByte(v[ir]));
        c.green.push_back(toByte(v[ig]));
        c.blue.push_back(toByte(v[ib]));
      }
      for (size_t k = 0; k < e.props.size(); ++k)
        if (extra_index[k] >= 0) c.float_values[extra_index[k]].push_back(float(v[k]));
    }
  }
  if (elements.empty() || std::none_of(elements.begin(), elements.end(), [](const Element& e) { return e.name == "vertex"; }))
    fail("no vertex element");
  return c;
}

}  // namespace rc::io

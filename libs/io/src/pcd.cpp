#include <rc/io/pcd.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace rc::io {

std::vector<char> lzfCompress(const char* in, size_t n) {
  std::vector<char> out;
  out.reserve(n + n / 32 + 16);
  constexpr int kHashBits = 14;
  std::vector<int64_t> table(size_t(1) << kHashBits, -1);
  size_t lit_start = 0;  // start of the pending literal run
  auto flushLiterals = [&](size_t end) {
    while (lit_start < end) {
      const size_t len = std::min<size_t>(32, end - lit_start);
      out.push_back(char(len - 1));
      out.insert(out.end(), in + lit_start, in + lit_start + len);
      lit_start += len;
    }
  };
  size_t i = 0;
  while (i + 2 < n) {
    const uint32_t h = ((uint32_t(uint8_t(in[i])) << 16) | (uint32_t(uint8_t(in[i + 1])) << 8) | uint8_t(in[i + 2])) * 2654435761u >> (32 - kHashBits);
    const int64_t ref = table[h];
    table[h] = int64_t(i);
    if (ref >= 0 && i - size_t(ref) - 1 < 8192 && std::memcmp(in + ref, in + i, 3) == 0) {
      size_t len = 3;
      const size_t maxlen = std::min<size_t>(264, n - i);
      while (len < maxlen && in[size_t(ref) + len] == in[i + len]) ++len;
      flushLiterals(i);
      const size_t off = i - size_t(ref) - 1;
      const size_t l = len - 2;
      if (l < 7) {
        out.push_back(char((l << 5) | (off >> 8)));
      } else {
        out.push_back(char((7 << 5) | (off >> 8)));
        out.push_back(char(l - 7));
      }
      out.push_back(char(off & 0xff));
      i += len;
      lit_start = i;
    } else {
      ++i;
    }
  }
  flushLiterals(n);
  return out;
}

std::vector<char> lzfDecompress(const char* in, size_t n, size_t expected) {
  std::vector<char> out(expected);
  size_t ip = 0, op = 0;
  auto bad = [](const char* why) { throw CloudError(std::string("corrupt LZF data: ") + why); };
  while (ip < n) {
    const unsigned ctrl = uint8_t(in[ip++]);
    if (ctrl < 32) {
      const size_t len = ctrl + 1;
      if (ip + len > n) bad("literal run past the end of the input");
      if (op + len > expected) bad("output longer than declared");
      std::memcpy(out.data() + op, in + ip, len);
      ip += len, op += len;
    } else {
      size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= n) bad("truncated length");
        len += uint8_t(in[ip++]);
      }
      if (ip >= n) bad("truncated back reference");
      const size_t back = ((ctrl & 0x1f) << 8) + uint8_t(in[ip++]) + 1;
      len += 2;
      if (back > op) bad("back reference before the start");
      if (op + len > expected) bad("output longer than declared");
      for (size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];
    }
  }
  if (op != expected) bad("output shorter than declared");
  return out;
}

namespace {

struct Field {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
};

double readValue(const char* p, const Field& f) {
  switch (f.type) {
    case 'F':
      if (f.size == 4) { float v; std::memcpy(&v, p, 4); return v; }
      if (f.size == 8) { double v; std::memcpy(&v, p, 8); return v; }
      break;
    case 'I':
      if (f.size == 1) { int8_t v; std::memcpy(&v, p, 1); return v; }
      if (f.size == 2) { int16_t v; std::memcpy(&v, p, 2); return v; }
      if (f.size == 4) { int32_t v; std::memcpy(&v, p, 4); return v; }
      if (f.size == 8) { int64_t v; std::memcpy(&v, p, 8); return double(v); }
      break;
    case 'U':
      if (f.size == 1) { uint8_t v; std::memcpy(&v, p, 1); return v; }
      if (f.size == 2) { uint16_t v; std::memcpy(&v, p, 2); return v; }
      if (f.size == 4) { uint32_t v; std::memcpy(&v, p, 4); return v; }
      if (f.size == 8) { uint64_t v; std::memcpy(&v, p, 8); return double(v); }
      break;
  }
  return 0;
}

uint32_t packedBits(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

std::string lower(std::string s) {
  for (auto& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

void writePcd(const std::string& path, const Cloud& c, PcdFormat format) {
  c.validate();
  std::ofstream out(path, std::ios::binary);
  if (!out) throw CloudError("cannot write '" + path + "': " + std::strerror(errno));
  const bool rgb = !c.red.empty();
  const size_t nf = 3 + (rgb ? 1 : 0) + c.float_names.size();
  std::vector<std::string> names = {"x", "y", "z"};
  if (rgb) names.push_back("rgb");
  for (auto& n : c.float_names) names.push_back(n);
  for (auto& n : names)
    if (n.empty() || n.find_first_of(" \t\r\n") != std::string::npos) throw CloudError("cannot write '" + path + "': bad field name '" + n + "'");
  out << "# .PCD v0.7 - Point Cloud Data file format\n";
  if (!c.comment.empty()) {
    std::istringstream cs(c.comment);
    for (std::string l; std::getline(cs, l);) out << "# " << l << "\n";
  }
  out << "VERSION 0.7\nFIELDS";
  for (auto& n : names) out << ' ' << n;
  out << "\nSIZE";
  for (size_t k = 0; k < nf; ++k) out << " 4";
  out << "\nTYPE";
  for (size_t k = 0; k < nf; ++k) out << " F";
  out << "\nCOUNT";
  for (size_t k = 0; k < nf; ++k) out << " 1";
  out << "\nWIDTH " << c.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << c.size() << "\nDATA "
      << (format == PcdFormat::Ascii ? "ascii" : format == PcdFormat::Binary ? "binary" : "binary_compressed") << "\n";
  const size_t n = c.size();
  auto column = [&](size_t k, size_t i) -> float {
    if (k == 0) return c.x[i];
    if (k == 1) return c.y[i];
    if (k == 2) return c.z[i];
    if (rgb && k == 3) {
      const uint32_t v = (uint32_t(c.red[i]) << 16) | (uint32_t(c.green[i]) << 8) | uint32_t(c.blue[i]);
      float f;
      std::memcpy(&f, &v, 4);
      return f;
    }
    return c.float_values[k - 3 - (rgb ? 1 : 0)][i];
  };
  if (format == PcdFormat::Ascii) {
    out.precision(9);
    for (size_t i = 0; i < n; ++i) {
      for (size_t k = 0; k < nf; ++k) {
        if (k) out << ' ';
        if (rgb && k == 3) out << ((uint32_t(c.red[i]) << 16) | (uint32_t(c.green[i]) << 8) | uint32_t(c.blue[i]));
        else {
          const float v = column(k, i);
          if (std::isnan(v)) out << "nan";
          else out << v;
        }
      }
      out << '\n';
    }
  } else if (format == PcdFormat::Binary) {
    std::vector<char> buf;
    const size_t chunk = 65536;
    for (size_t i0 = 0; i0 < n; i0 += chunk) {
      const size_t i1 = std::min(n, i0 + chunk);
      buf.resize((i1 - i0) * nf * 4);
      char* p = buf.data();
      for (size_t i = i0; i < i1; ++i)
        for (size_t k = 0; k < nf; ++k, p += 4) {
          const float v = column(k, i);
          std::memcpy(p, &v, 4);
        }
      out.write(buf.data(), std::streamsize(buf.size()));
    }
  } else {
    // Column-major (all x, then all y, ...), LZF-compressed, sizes first.
    std::vector<char> raw(n * nf * 4);
    for (size_t k = 0; k < nf; ++k)
      for (size_t i = 0; i < n; ++i) {
        const float v = column(k, i);
        std::memcpy(raw.data() + (k * n + i) * 4, &v, 4);
      }
    const std::vector<char> z = lzfCompress(raw.data(), raw.size());
    const uint32_t sizes[2] = {uint32_t(z.size()), uint32_t(raw.size())};
    if (raw.size() > 0xffffffffu) throw CloudError("cannot write '" + path + "': too large for binary_compressed");
    out.write(reinterpret_cast<const char*>(sizes), 8);
    out.write(z.data(), std::streamsize(z.size()));
  }
  if (!out) throw CloudError("writing '" + path + "' failed: " + std::strerror(errno));
}

Cloud readPcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CloudError("cannot open '" + path + "': " + std::strerror(errno));
  auto fail = [&](const std::string& why) { throw CloudError("'" + path + "' is not a readable PCD file: " + why); };
  std::vector<Field> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  uint64_t width = 0, height = 1, points = 0;
  bool have_points = false, have_width = false;
  std::string data, comments;
  std::string line;
  for (int guard = 0;; ++guard) {
    if (guard > 1000 || !std::getline(in, line)) fail("the header has no DATA line");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      std::string t = line.substr(1);
      if (!t.empty() && t[0] == ' ') t.erase(0, 1);
      if (t.rfind(".PCD", 0) != 0) comments += (comments.empty() ? "" : "\n") + t;
      continue;
    }
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "VERSION") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      for (std::string f; ls >> f;) fields.push_back({f});
    } else if (key == "SIZE") {
      for (int v; ls >> v;) sizes.push_back(v);
    } else if (key == "TYPE") {
      for (std::string t; ls >> t;) types.push_back(t.empty() ? '?' : t[0]);
    } else if (key == "COUNT") {
      for (int v; ls >> v;) counts.push_back(v);
    } else if (key == "WIDTH") {
      if (!(ls >> width)) fail("bad WIDTH");
      have_width = true;
    } else if (key == "HEIGHT") {
      if (!(ls >> height)) fail("bad HEIGHT");
    } else if (key == "VIEWPOINT") {
      continue;
    } else if (key == "POINTS") {
      if (!(ls >> points)) fail("bad POINTS");
      have_points = true;
    } else if (key == "DATA") {
      ls >> data;
      break;
    } else {
      fail("unknown header line '" + line + "'");
    }
  }
  if (fields.empty()) fail("no FIELDS");
  if (sizes.empty()) sizes.assign(fields.size(), 4);
  if (types.empty()) types.assign(fields.size(), 'F');
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size())
    fail("FIELDS, SIZE, TYPE and COUNT differ in length");
  for (size_t k = 0; k < fields.size(); ++k) {
    Field& f = fields[k];
    f.size = sizes[k], f.type = types[k], f.count = counts[k];
    const bool ok = (f.type == 'F' && (f.size == 4 || f.size == 8)) ||
                    ((f.type == 'I' || f.type == 'U') && (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8));
    if (!ok) fail("field '" + f.name + "' has an unsupported TYPE/SIZE " + std::string(1, f.type) + std::to_string(f.size));
    if (f.count < 1 || f.count > 4096) fail("field '" + f.name + "' has a bad COUNT");
  }
  if (!have_points) {
    if (!have_width) fail("no POINTS and no WIDTH");
    points = width * height;
  }
  if (have_width && width * height != points) fail("WIDTH x HEIGHT differs from POINTS");
  if (points > (uint64_t(1) << 31)) fail("too many points (" + std::to_string(points) + ")");
  const std::string fmt = lower(data);
  if (fmt != "ascii" && fmt != "binary" && fmt != "binary_compressed") fail("unknown DATA '" + data + "'");
  // Columns: offset of each field (in a point record), where it goes.
  int ix = -1, iy = -1, iz = -1, irgb = -1;
  size_t stride = 0;
  std::vector<size_t> offset(fields.size());
  for (size_t k = 0; k < fields.size(); ++k) {
    offset[k] = stride;
    stride += size_t(fields[k].size) * size_t(fields[k].count);
    const std::string& nm = fields[k].name;
    if (fields[k].count != 1) continue;
    if (nm == "x") ix = int(k);
    else if (nm == "y") iy = int(k);
    else if (nm == "z") iz = int(k);
    else if ((nm == "rgb" || nm == "rgba") && fields[k].size == 4) irgb = int(k);
  }
  if (ix < 0 || iy < 0 || iz < 0) fail("the fields have no x, y and z");
  Cloud c;
  c.comment = comments;
  // Float property columns: (field, element) -> property index.
  struct Col { size_t field; int elem; size_t prop; };
  std::vector<Col> cols;
  for (size_t k = 0; k < fields.size(); ++k) {
    if (int(k) == ix || int(k) == iy || int(k) == iz || int(k) == irgb || fields[k].name == "_") continue;
    for (int e = 0; e < fields[k].count; ++e) {
      cols.push_back({k, e, c.float_names.size()});
      c.float_names.push_back(fields[k].count == 1 ? fields[k].name : fields[k].name + "_" + std::to_string(e));
      c.float_values.emplace_back();
    }
  }
  const size_t n = size_t(points);
  // Reading binary: the declared count must fit in the file.
  const std::streampos data_start = in.tellg();
  in.seekg(0, std::ios::end);
  const uint64_t bytes = uint64_t(std::max<std::streamoff>(0, in.tellg() - data_start));
  in.seekg(data_start);
  std::vector<char> rec;  // row-major records
  if (fmt == "binary") {
    if (uint64_t(n) * stride > bytes) fail("truncated data (" + std::to_string(n) + " points declared, " + std::to_string(bytes / std::max<size_t>(1, stride)) + " present)");
    rec.resize(n * stride);
    in.read(rec.data(), std::streamsize(rec.size()));
    if (!in) fail("truncated data");
  } else if (fmt == "binary_compressed") {
    uint32_t sz[2];
    if (!in.read(reinterpret_cast<char*>(sz), 8)) fail("truncated compressed header");
    if (sz[1] != n * stride) fail("the uncompressed size " + std::to_string(sz[1]) + " does not match the fields (" + std::to_string(n * stride) + ")");
    if (sz[0] > bytes) fail("truncated compressed data");
    std::vector<char> z(sz[0]);
    if (!in.read(z.data(), std::streamsize(z.size()))) fail("truncated compressed data");
    std::vector<char> soa;
    try {
      soa = lzfDecompress(z.data(), z.size(), sz[1]);
    } catch (const CloudError& e) {
      fail(e.what());
    }
    // Column-major per field (each field's count * size bytes per point) -> records.
    rec.resize(n * stride);
    size_t base = 0;
    for (size_t k = 0; k < fields.size(); ++k) {
      const size_t fs = size_t(fields[k].size) * size_t(fields[k].count);
      for (size_t i = 0; i < n; ++i) std::memcpy(rec.data() + i * stride + offset[k], soa.data() + base + i * fs, fs);
      base += fs * n;
    }
  }
  c.x.resize(n), c.y.resize(n), c.z.resize(n);
  for (auto& col : c.float_values) col.resize(n);
  if (irgb >= 0) c.red.resize(n), c.green.resize(n), c.blue.resize(n);
  auto setRgb = [&](size_t i, uint32_t v) {
    c.red[i] = uint8_t((v >> 16) & 0xff), c.green[i] = uint8_t((v >> 8) & 0xff), c.blue[i] = uint8_t(v & 0xff);
  };
  if (fmt == "ascii") {
    std::vector<double> vals;
    for (size_t i = 0; i < n; ++i) {
      for (size_t k = 0; k < fields.size(); ++k)
        for (int e = 0; e < fields[k].count; ++e) {
          std::string tok;
          if (!(in >> tok)) fail("truncated data at point " + std::to_string(i) + " of " + std::to_string(n));
          char* end = nullptr;
          const double v = std::strtod(tok.c_str(), &end);
          if (end != tok.c_str() + tok.size()) fail("non-numeric value '" + tok + "' at point " + std::to_string(i));
          if (int(k) == ix) c.x[i] = float(v);
          else if (int(k) == iy) c.y[i] = float(v);
          else if (int(k) == iz) c.z[i] = float(v);
          else if (int(k) == irgb) {
            // PCL writes rgb as the float's bit pattern printed as an unsigned integer, or (type F)
            // as the float itself.
            if (fields[k].type == 'F' && (tok.find('.') != std::string::npos || tok.find('e') != std::string::npos)) {
              const float f = float(v);
              uint32_t bits;
              std::memcpy(&bits, &f, 4);
              setRgb(i, bits);
            } else {
              setRgb(i, uint32_t(std::llround(std::clamp(v, 0.0, 4294967295.0))));
            }
          }
        }
    }
    // Second pass for properties would need the tokens; simpler to re-read: done below.
  }
  if (fmt == "ascii") {
    // Re-read for the float properties (kept separate so the loop above stays simple).
    in.clear();
    in.seekg(data_start);
    for (size_t i = 0; i < n; ++i) {
      size_t ci = 0;
      for (size_t k = 0; k < fields.size(); ++k)
        for (int e = 0; e < fields[k].count; ++e) {
          std::string tok;
          in >> tok;
          if (ci < cols.size() && cols[ci].field == k && cols[ci].elem == e) {
            c.float_values[cols[ci].prop][i] = float(std::strtod(tok.c_str(), nullptr));
            ++ci;
          }
        }
    }
  } else {
    for (size_t i = 0; i < n; ++i) {
      const char* r = rec.data() + i * stride;
      c.x[i] = float(readValue(r + offset[size_t(ix)], fields[size_t(ix)]));
      c.y[i] = float(readValue(r + offset[size_t(iy)], fields[size_t(iy)]));
      c.z[i] = float(readValue(r + offset[size_t(iz)], fields[size_t(iz)]));
      if (irgb >= 0) setRgb(i, packedBits(r + offset[size_t(irgb)]));
      for (const Col& col : cols) {
        const Field& f = fields[col.field];
        c.float_values[col.prop][i] = float(readValue(r + offset[col.field] + size_t(col.elem * f.size), f));
      }
    }
  }
  return c;
}

namespace {
std::string extension(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return lower(path.substr(dot + 1));
}
}  // namespace

Cloud readCloud(const std::string& path) {
  const std::string e = extension(path);
  if (e == "ply") return readPly(path);
  if (e == "pcd") return readPcd(path);
  throw CloudError("'" + path + "': unknown cloud format (expected .ply or .pcd)");
}

void writeCloud(const std::string& path, const Cloud& cloud) {
  const std::string e = extension(path);
  if (e == "ply") return writePly(path, cloud);
  if (e == "pcd") return writePcd(path, cloud);
  throw CloudError("'" + path + "': unknown cloud format (expected .ply or .pcd)");
}

}  // namespace rc::io

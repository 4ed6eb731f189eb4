#pragma once
// A point cloud as columns of named float properties (x, y, z always; any others, e.g.
// intensity, temperature, red/green/blue as uchar), written and read as PLY (binary little endian
// or ASCII) that CloudCompare and MeshLab open.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rc::io {

struct CloudError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Cloud {
  std::vector<float> x, y, z;
  // Extra float properties, each as long as x.
  std::vector<std::string> float_names;
  std::vector<std::vector<float>> float_values;
  // Optional colour (uchar red green blue), empty or as long as x.
  std::vector<uint8_t> red, green, blue;
  std::string comment;  // header comments, one per line (PLY: one "comment" line each)

  size_t size() const { return x.size(); }
  // Adds (or finds) a float property and returns its column.
  std::vector<float>& property(const std::string& name);
  const std::vector<float>* find(const std::string& name) const;
  // Throws CloudError if columns differ in length.
  void validate() const;
};

// Binary little-endian PLY by default; throws CloudError on I/O errors.
void writePly(const std::string& path, const Cloud& cloud, bool binary = true);
// Reads ASCII or binary (little/big endian) PLY vertices: x y z, float/double/int properties as
// floats, red/green/blue (uchar) as colour. Faces and other elements are skipped. Throws
// CloudError with the file and what is wrong.
Cloud readPly(const std::string& path);

}  // namespace rc::io

#pragma once
// PCD (Point Cloud Library) files for rc::io::Cloud: read ASCII, binary and binary_compressed
// (LZF), write ASCII, binary or binary_compressed. Fields: x y z; rgb / rgba (packed as PCL does,
// float or uint32) <-> red green blue; every other scalar field (any of I/U/F, 1/2/4/8 bytes) as a
// float property (intensity, temperature, normal_x, ...); fields with COUNT > 1 become name_0,
// name_1, ... Errors are rc::io::CloudError naming the file and the problem.
#include <rc/io/cloud.hpp>

#include <string>
#include <vector>

namespace rc::io {

enum class PcdFormat { Ascii, Binary, BinaryCompressed };

void writePcd(const std::string& path, const Cloud& cloud, PcdFormat format = PcdFormat::Binary);
Cloud readPcd(const std::string& path);

// Either format by extension (.ply / .pcd, case-insensitive); CloudError otherwise.
Cloud readCloud(const std::string& path);
void writeCloud(const std::string& path, const Cloud& cloud);

// LZF (the compression of PCD binary_compressed). decompress throws CloudError on corrupt input.
std::vector<char> lzfCompress(const char* data, size_t size);
std::vector<char> lzfDecompress(const char* data, size_t size, size_t expected_size);

}  // namespace rc::io

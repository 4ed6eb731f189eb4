// libFuzzer target: the PLY reader (ASCII and binary, both byte orders) on any bytes, through a
// memory file because readPly takes a path. Only rc::io::CloudError may come out.
#include <rc/io/cloud.hpp>

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const int fd = memfd_create("fuzz_ply", 0);
  if (fd < 0) std::abort();
  if (ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != ssize_t(size)) std::abort();
  static const std::string path = "/proc/self/fd/" + std::to_string(fd);
  try {
    const auto c = rc::io::readPly(path);
    c.validate();
  } catch (const rc::io::CloudError&) {
  }
  return 0;
}

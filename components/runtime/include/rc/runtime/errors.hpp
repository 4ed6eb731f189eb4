#pragma once
// The component layer's configuration error, Ice-free so that headers without Ice (the driver
// registry) can throw it; component.hpp includes it.
#include <stdexcept>

namespace rc::runtime {

// A missing or malformed configuration entry; what() names the key and the file.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace rc::runtime

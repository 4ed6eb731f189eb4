#pragma once
// What rc-record and rc-replay share: the default config file and argv for the runtime.
#include <cstdlib>
#include <string>
#include <vector>

namespace rc::record_cli {

// $RC_ROOT/etc/recorder.conf when tools/rc runs us, else the source tree's.
inline std::string defaultConfig() {
  const char* root = std::getenv("RC_ROOT");
  return std::string(root && *root ? root : RC_SOURCE_ROOT) + "/etc/recorder.conf";
}

// argv for rc::runtime::runMain: program, --Ice.Config=CONF, then the overrides.
struct Argv {
  std::vector<std::string> args;
  std::vector<char*> ptrs;
  char** get() {
    ptrs.clear();
    for (auto& a : args) ptrs.push_back(a.data());
    ptrs.push_back(nullptr);
    return ptrs.data();
  }
  int count() const { return int(args.size()); }
};

inline bool parseNumber(const std::string& s, double& out) {
  try {
    size_t used = 0;
    out = std::stod(s, &used);
    return used == s.size() && out == out && out < 1e300 && out > -1e300;
  } catch (...) {
    return false;
  }
}

}  // namespace rc::record_cli

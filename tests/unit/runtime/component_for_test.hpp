#pragma once
// A Component built as the component's main() builds it, from one of the shipped configs
// (etc/<file>) with --Key=Value overrides, for tests that make drivers the way the component does.
// Nothing is served or started: the communicator only parses proxies.
#include <rc/runtime/component.hpp>

#include <memory>
#include <string>
#include <vector>

namespace rc::runtime::testing {

inline std::unique_ptr<Component> componentFor(const std::string& name, const std::string& config_path,
                                               const std::vector<std::string>& overrides = {}) {
  std::vector<std::string> args{name, config_path};
  for (const std::string& o : overrides) args.push_back("--" + o);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return std::make_unique<Component>(name, int(args.size()), argv.data());
}

}  // namespace rc::runtime::testing

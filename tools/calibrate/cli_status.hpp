#pragma once
// rc-calibrate's subcommands share one exit-status contract (the help text in main.cpp):
// 0 written; 2 bad input (one line on stderr naming the subcommand, nothing written); 3 refused
// (the fit cannot be trusted, nothing written); 1 any other error.
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <utility>

namespace rc::calibrate_tool {

struct InputError : std::runtime_error {  // exit status 2
  using std::runtime_error::runtime_error;
};
struct Refused : std::runtime_error {  // exit status 3
  using std::runtime_error::runtime_error;
};

// Runs the subcommand `name` (e.g. "pan-bundle") and maps what it throws to the exit status.
template <class Run>
int runWithExitStatus(const char* name, Run&& run) {
  try {
    return std::forward<Run>(run)();
  } catch (const InputError& e) {
    std::fprintf(stderr, "rc-calibrate %s: %s\n", name, e.what());
    return 2;
  } catch (const Refused& e) {
    std::fprintf(stderr, "rc-calibrate %s: refused, nothing written: %s\n", name, e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-calibrate %s: %s\n", name, e.what());
    return 1;
  }
}

}  // namespace rc::calibrate_tool

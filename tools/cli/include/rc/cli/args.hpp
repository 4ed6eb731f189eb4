#pragma once
// The command line of the project's C++ tools, one option at a time:
//
//   rc::cli::Args args(argc, argv, kUsage);
//   while (args.next()) {
//     const std::string& a = args.arg();
//     if (a == "--out") out = args.value();
//     else if (a == "--voxel") voxel_m = args.number();
//     else ...
//   }
//
// With a usage text, next() answers -h and --help itself: the usage on stdout, exit status 0.
// value() takes the word after the option ("--out needs a value" when there is none), number()
// reads it as a finite number ("--voxel needs a number, got 'x'"); both throw
// std::invalid_argument, which a tool reports with its usage.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <stdexcept>
#include <string>

namespace rc::cli {

class Args {
 public:
  Args(int argc, char** argv, const char* usage = nullptr) : argc_(argc), argv_(argv), usage_(usage) {}

  // Moves to the next word; false after the last.
  bool next() {
    if (i_ + 1 >= argc_) return false;
    arg_ = argv_[++i_];
    if (usage_ && (arg_ == "-h" || arg_ == "--help")) {
      std::fputs(usage_, stdout);
      std::exit(0);
    }
    return true;
  }
  const std::string& arg() const { return arg_; }

  // The word after the current one (consumed).
  std::string value() {
    if (i_ + 1 >= argc_) throw std::invalid_argument(arg_ + " needs a value");
    return argv_[++i_];
  }
  // value() as a finite number.
  double number() {
    const std::string v = value();
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (!end || *end || !std::isfinite(d)) throw std::invalid_argument(arg_ + " needs a number, got '" + v + "'");
    return d;
  }

 private:
  int argc_;
  char** argv_;
  const char* usage_;
  int i_ = 0;
  std::string arg_;
};

// For a tool that looks its options up by name (its own arg(argc, argv, "--seed", "1")): checks
// the whole command line first. -h or --help prints the usage on stdout and exits 0; every other
// word must be an option of `values` followed by its value, or one of `flags`; else it throws
// std::invalid_argument ("unknown option '--x'", "--seed needs a value").
inline void checkOptions(int argc, char** argv, const char* usage, std::initializer_list<const char*> values,
                         std::initializer_list<const char*> flags = {}) {
  Args args(argc, argv, usage);
  auto in = [](const std::string& a, std::initializer_list<const char*> set) {
    for (const char* s : set)
      if (a == s) return true;
    return false;
  };
  while (args.next()) {
    const std::string& a = args.arg();
    if (in(a, values))
      args.value();
    else if (!in(a, flags))
      throw std::invalid_argument("unknown option '" + a + "' (--help lists the options)");
  }
}

}  // namespace rc::cli

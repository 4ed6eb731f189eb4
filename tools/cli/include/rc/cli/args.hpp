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

}  // namespace rc::cli

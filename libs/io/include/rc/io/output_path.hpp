#pragma once
// Where a client-named file may be written: inside one output folder only. Used by every
// component that saves files on request (fusion, mapper, novelty).
#include <stdexcept>
#include <string>
#include <vector>

namespace rc::io {

// The name is unsafe or unsupported; what() says why (for the client).
struct OutputPathError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// The path of `name` inside `dir` (lexically normal). Throws OutputPathError when name is empty,
// holds a NUL, is absolute, has a '..' component, has no file name before its extension, or does
// not end in one of `extensions` (compared ignoring case).
std::string safeOutputPath(const std::string& dir, const std::string& name,
                           const std::vector<std::string>& extensions = {".ply", ".pcd"});

}  // namespace rc::io

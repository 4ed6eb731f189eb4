#include <rc/io/output_path.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace rc::io {

std::string safeOutputPath(const std::string& dir, const std::string& name, const std::vector<std::string>& extensions) {
  namespace fs = std::filesystem;
  if (name.empty()) throw OutputPathError("must name a file inside the output folder, e.g. 'sweep.ply'");
  if (name.find('\0') != std::string::npos) throw OutputPathError("contains a NUL character");
  const fs::path p(name);
  if (p.is_absolute() || name[0] == '/' || name[0] == '\\')
    throw OutputPathError("'" + name + "' is absolute: give a path relative to the output folder " + dir);
  for (const auto& part : p)
    if (part == "..") throw OutputPathError("'" + name + "' contains '..': files are written inside the output folder only");
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) {
    std::string list;
    for (size_t i = 0; i < extensions.size(); ++i) list += (i ? i + 1 == extensions.size() ? " or " : ", " : "") + extensions[i];
    throw OutputPathError("'" + name + "' must end in " + list);
  }
  if (p.filename().string().size() == ext.size()) throw OutputPathError("'" + name + "' has no file name before the extension");
  return (fs::path(dir) / p).lexically_normal().string();
}

}  // namespace rc::io

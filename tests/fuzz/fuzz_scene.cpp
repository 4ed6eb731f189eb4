// libFuzzer target: the scene parser on any text (mesh files resolve in a folder that does not
// exist, so only the text itself is parsed). Only rc::sim::SceneError may come out.
#include <rc/simulation/scene.hpp>

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto s = rc::sim::Scene::parse(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz",
                                         "/nonexistent-rc-fuzz");
    (void)s.name();
  } catch (const rc::sim::SceneError&) {
  }
  return 0;
}

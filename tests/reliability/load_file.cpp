// rc_load_file KIND FILE: loads FILE with one of the project's readers (ply, scene, recording)
// as the tools do; prints "ok" and a size, or the reader's error; exit 0 / 1. A crash, a hang
// or an exception of an unexpected type is what the bad-files test looks for.
#include <rc/io/cloud.hpp>
#include <rc/recording/recording.hpp>
#include <rc/simulation/scene.hpp>

#include <cstdio>
#include <string>

int main(int argc, char* argv[]) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: rc_load_file ply|scene|recording FILE\n");
    return 2;
  }
  const std::string kind = argv[1], path = argv[2];
  try {
    if (kind == "ply") {
      const auto c = rc::io::readPly(path);
      std::printf("ok: %zu points\n", c.size());
    } else if (kind == "scene") {
      const auto s = rc::sim::Scene::load(path);
      std::printf("ok: scene %s\n", s.name().c_str());
    } else if (kind == "recording") {
      rc::recording::Reader r(path);
      std::printf("ok: %s\n", r.recovery().summary().c_str());
      size_t n = 0;
      for (rc::recording::Record rec; r.next(rec);) ++n;
      std::printf("%zu records\n", n);
      return r.recovery().clean() ? 0 : 1;
    } else {
      std::fprintf(stderr, "unknown kind '%s'\n", kind.c_str());
      return 2;
    }
  } catch (const rc::io::CloudError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const rc::sim::SceneError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const rc::recording::RecordingError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "untyped error (%s): %s\n", typeid(e).name(), e.what());
    return 3;
  }
  return 0;
}

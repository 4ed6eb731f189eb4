#include <rc/runtime/rig.hpp>

namespace rc::runtime {

namespace {

// Config as the rig reader's key source.
class ConfigKeys : public rc::geometry::RigKeys {
 public:
  explicit ConfigKeys(Config& cfg) : cfg_(cfg) {}
  bool has(const std::string& key) const override { return cfg_.has(key); }
  std::string str(const std::string& key, const std::string& def) override { return cfg_.str(key, def); }
  double number(const std::string& key, double def) override { return cfg_.number(key, def); }
  int integer(const std::string& key, int def) override { return cfg_.integer(key, def); }
  bool flag(const std::string& key, bool def) override { return cfg_.flag(key, def); }
  std::string source() const override { return cfg_.source(); }

 private:
  Config& cfg_;
};

template <class F>
auto read(Config& cfg, F f) {
  ConfigKeys keys(cfg);
  try {
    return f(keys);
  } catch (const rc::geometry::RigError& e) {
    throw ConfigError(e.what());
  }
}

}  // namespace

Rig readRig(Config& cfg) {
  return read(cfg, [](ConfigKeys& k) { return rc::geometry::readRig(k); });
}
CameraMount readCameraMount(Config& cfg) {
  return read(cfg, [](ConfigKeys& k) { return rc::geometry::readCameraMount(k); });
}
ThermalMount readThermalMount(Config& cfg) {
  return read(cfg, [](ConfigKeys& k) { return rc::geometry::readThermalMount(k); });
}

}  // namespace rc::runtime

#pragma once
// A driver registry: one per device kind (laser, actuator, camera, thermal camera), a table of
// names and factories that the component reads its `<Kind>.Driver` key against.
//
//   // drivers.cpp of the component: the one table of its drivers, one line each.
//   const LaserDrivers& laserDrivers() {
//     static const LaserDrivers r("laser", {
//         {"sim", makeSimLaser},    // sim_drivers.cpp
//         {"scip", makeScipLaser},  // scip_laser_driver.cpp
//     });
//     return r;
//   }
//   auto driver = laserDrivers().fromConfig(c.config(), "Laser3D.Driver", "sim", c);
//
// An explicit table rather than self-registering objects: a driver's object file in a static
// library is linked only if something refers to it, and a static registrar refers to nothing, so
// the linker may drop it silently. The table refers to every factory, so whatever links the table
// has every driver. Header-only and Ice-free; the factories' arguments are the component's own.
#include <rc/runtime/errors.hpp>

#include <initializer_list>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace rc::runtime {

// A driver name the registry does not know; what() lists the known ones.
struct UnknownDriver : ConfigError {
  UnknownDriver(const std::string& message, std::string kind, std::string name, std::vector<std::string> known)
      : ConfigError(message), kind(std::move(kind)), name(std::move(name)), known(std::move(known)) {}
  std::string kind;                // "laser", "camera", ...
  std::string name;                // the name asked for
  std::vector<std::string> known;  // the registered names, in table order
};

template <class Driver, class... Args>
class DriverRegistry {
 public:
  using Factory = std::unique_ptr<Driver> (*)(Args...);
  struct Entry {
    std::string name;
    Factory make;
  };

  // Throws std::invalid_argument for an empty or repeated name or a null factory (a programming
  // error in the table, found by the registry's unit test on the first call).
  DriverRegistry(std::string kind, std::initializer_list<Entry> entries) : kind_(std::move(kind)), entries_(entries) {
    for (size_t i = 0; i < entries_.size(); ++i) {
      if (entries_[i].name.empty()) throw std::invalid_argument(kind_ + " driver table: an entry has no name");
      if (!entries_[i].make) throw std::invalid_argument(kind_ + " driver '" + entries_[i].name + "' has no factory");
      for (size_t j = 0; j < i; ++j)
        if (entries_[j].name == entries_[i].name)
          throw std::invalid_argument(kind_ + " driver '" + entries_[i].name + "' is registered twice");
    }
  }

  const std::string& kind() const { return kind_; }

  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const Entry& e : entries_) out.push_back(e.name);
    return out;
  }

  bool has(const std::string& name) const { return find(name) != nullptr; }

  // The known names as a message lists them: 'sim' or 'scip'; 'a', 'b' or 'c'.
  std::string listed() const {
    std::string out;
    for (size_t i = 0; i < entries_.size(); ++i) {
      if (i > 0) out += i + 1 == entries_.size() ? " or " : ", ";
      out += "'" + entries_[i].name + "'";
    }
    return out;
  }

  // The driver `name`, made with args; UnknownDriver if no driver has that name.
  template <class... A>
  std::unique_ptr<Driver> make(const std::string& name, A&&... args) const {
    if (const Entry* e = find(name)) return e->make(std::forward<A>(args)...);
    throw UnknownDriver("unknown " + kind_ + " driver '" + name + "': known are " + listed(), kind_, name, names());
  }

  // The driver named by config key `key` (default `def`); an unknown name is an UnknownDriver
  // whose message names the key, the config file and the known drivers. Cfg is
  // rc::runtime::Config (anything with str(key, default) and source()).
  template <class Cfg, class... A>
  std::unique_ptr<Driver> fromConfig(Cfg& cfg, const std::string& key, const std::string& def, A&&... args) const {
    const std::string name = cfg.str(key, def);
    if (const Entry* e = find(name)) return e->make(std::forward<A>(args)...);
    throw UnknownDriver("config key '" + key + "' in " + cfg.source() + " must be " + listed() + ", got '" + name + "'",
                        kind_, name, names());
  }

 private:
  const Entry* find(const std::string& name) const {
    for (const Entry& e : entries_)
      if (e.name == name) return &e;
    return nullptr;
  }
  std::string kind_;
  std::vector<Entry> entries_;
};

}  // namespace rc::runtime

#pragma once
// The component runtime: every component's main() is
//
//   return rc::runtime::runMain("laser3d", argc, argv, [](rc::runtime::Component& c) {
//     ... read config, add servants to c.adapter("Laser3D"), c.setCompute(...) ...
//     return c.run();
//   });
//
// It reads the Ice property file given as `--Ice.Config=FILE` or as a bare path, applies
// `--Key=Value` overrides, serves RoboComp's CommonBehavior, runs the compute loop at its period,
// and shuts down on SIGINT/SIGTERM or killYourSelf().
#include <rc/runtime/errors.hpp>
#include <rc/runtime/log.hpp>
#include <rc/runtime/peer.hpp>

#include <Ice/Ice.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace rc::runtime {

// Typed access to the component's properties; each value read is logged once with its origin.
class Config {
 public:
  Config(Ice::PropertiesPtr props, std::string source);
  bool has(const std::string& key) const;
  std::string str(const std::string& key, const std::string& def);
  std::string required(const std::string& key, const std::string& what_it_is);
  int integer(const std::string& key, int def);
  double number(const std::string& key, double def);
  bool flag(const std::string& key, bool def);
  const std::string& source() const { return source_; }
  // A path from the config, relative paths taken from the config file's folder.
  std::string path(const std::string& key, const std::string& def);
  Ice::PropertiesPtr properties() const { return props_; }

 private:
  void logged(const std::string& key, const std::string& value, bool dflt);
  Ice::PropertiesPtr props_;
  std::string source_;
  std::string base_dir_;
  std::map<std::string, std::string> seen_;
  std::mutex mutex_;
};

// Exponential back-off: 0.25 s doubling up to max_s.
class Backoff {
 public:
  explicit Backoff(double max_s = 5.0) : max_s_(max_s) {}
  bool due() const { return std::chrono::steady_clock::now() >= next_; }
  double fail();  // schedules the next try, returns the delay in s
  void succeed() { delay_s_ = 0; next_ = {}; }

 private:
  double max_s_;
  double delay_s_ = 0;
  std::chrono::steady_clock::time_point next_{};
};

struct ParameterDef {
  std::string value;
  std::string type;
  bool editable = false;
  std::function<void(const std::string&)> set;  // throws std::invalid_argument on a bad value
};

class Component {
 public:
  Component(std::string name, int argc, char* argv[]);
  ~Component();
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;

  const std::string& name() const { return name_; }
  Config& config() { return *config_; }
  const Ice::CommunicatorPtr& communicator() const { return communicator_; }

  // The adapter named `name`, endpoints from `<name>.Endpoints` (required).
  Ice::ObjectAdapterPtr adapter(const std::string& name);

  // The proxy in key `key`; `hint` says what to start if it is missing or unreachable.
  Ice::ObjectPrxPtr proxy(const std::string& key, const std::string& hint);
  template <class Prx>
  std::shared_ptr<Prx> proxy(const std::string& key, const std::string& hint) {
    return Ice::uncheckedCast<Prx>(proxy(key, hint));
  }

  // Calls fn every period_ms on the compute thread (exceptions are logged, the loop goes on).
  void setCompute(std::function<void()> fn, int period_ms);
  int period() const { return period_ms_.load(); }
  void setPeriod(int ms);

  // Work done every ~250 ms on the maintenance thread (reconnects, subscriptions).
  void addMaintenance(std::function<void()> fn);

  // A peer this component serves from (hardware, the simulator, a remote server), owned by the
  // component: shutdown() moves it to ShuttingDown. what: "the base"; hint: what to start.
  Peer& peer(const std::string& what, const std::string& hint);

  void addParameter(const std::string& name, ParameterDef def);
  std::map<std::string, ParameterDef> parameters();
  void setParameter(const std::string& name, const std::string& value);

  // Runs until shutdown; returns the process exit code.
  int run();
  void shutdown();
  bool stopping() const { return stopping_.load(); }
  // Sleeps up to `s`, returning early (true) when shutting down.
  bool sleepFor(double s);
  double secondsAwake() const;
  bool running() const { return running_.load(); }

 private:
  void computeLoop();
  void maintenanceLoop();

  std::string name_;
  Ice::CommunicatorPtr communicator_;
  std::unique_ptr<Config> config_;
  std::map<std::string, Ice::ObjectAdapterPtr> adapters_;
  std::function<void()> compute_;
  std::vector<std::function<void()>> maintenance_;
  std::atomic<int> period_ms_{100};
  std::atomic<bool> stopping_{false};
  std::atomic<bool> running_{false};
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::string, ParameterDef> params_;
  std::vector<std::unique_ptr<Peer>> peers_;
  std::chrono::steady_clock::time_point started_;
  std::thread compute_thread_, maintenance_thread_;
};

// A thread working for a component (acquisition, simulation), joined when it leaves scope. When
// that happens without join() (main's body threw: an endpoint already in use, a bad servant), it
// first shuts the component down and calls `wake` (to release anything the thread waits on), so
// the process ends with its error message instead of std::terminate.
class ComponentThread {
 public:
  ComponentThread(Component& c, std::function<void()> fn, std::function<void()> wake = {})
      : c_(c), wake_(std::move(wake)), t_(std::move(fn)) {}
  ~ComponentThread() {
    if (!t_.joinable()) return;
    c_.shutdown();
    if (wake_) wake_();
    t_.join();
  }
  ComponentThread(const ComponentThread&) = delete;
  ComponentThread& operator=(const ComponentThread&) = delete;
  void join() {
    if (t_.joinable()) t_.join();
  }

 private:
  Component& c_;
  std::function<void()> wake_;
  std::thread t_;
};

// Keeps a device open and working until shutdown: calls open() with back-off until it succeeds
// (the peer is then attached), then step() until it throws (the peer is lost, open() is tried
// again). Each distinct failure is logged once, recorded in the peer (its refusals carry it) and
// passed to on_failed when given.
void runDevice(Component& c, Peer& peer, const std::function<void()>& open, const std::function<void()>& step,
               const std::function<void(const std::string&)>& on_failed = {});

// The peer of a sensor component's device (what: "the camera"): while the config's driver_key
// names the driver "sim" (its default), the simulator, with the hint "start the simulator (tools/rc
// run simulator)"; else the device, with device_hint() (called only then, so that a device key
// is read only for a real device).
Peer& devicePeer(Component& c, const std::string& what, const std::string& driver_key,
                 const std::function<std::string()>& device_hint);

// Runs body with the component, turning any exception into one clear line and exit code 1.
int runMain(const std::string& name, int argc, char* argv[], const std::function<int(Component&)>& body);

// Keeps large buffers between calls instead of returning them to the system, so that a big
// message per call does not page-fault on every page, and keeps one malloc arena for all threads
// (see docs/architecture.md, "Memory"). runMain calls it before any thread starts.
void keepLargeBuffers();

// A short, single-line description of an exception for logs.
std::string describe(const std::exception& e);

}  // namespace rc::runtime

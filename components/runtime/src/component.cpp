#include <rc/runtime/component.hpp>

#include <CommonBehavior.h>

#include <malloc.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

namespace rc::runtime {

// ---------------- Config ----------------

Config::Config(Ice::PropertiesPtr props, std::string source) : props_(std::move(props)), source_(std::move(source)) {
  const auto slash = source_.find_last_of('/');
  base_dir_ = slash == std::string::npos ? "." : source_.substr(0, slash);
}

bool Config::has(const std::string& key) const { return !props_->getProperty(key).empty(); }

void Config::logged(const std::string& key, const std::string& value, bool dflt) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = seen_.find(key);
  if (it != seen_.end() && it->second == value) return;
  seen_[key] = value;
  info("config ", key, " = ", value.empty() ? "(empty)" : value, dflt ? " (default)" : "");
}

std::string Config::str(const std::string& key, const std::string& def) {
  const std::string v = props_->getProperty(key);
  if (v.empty()) {
    logged(key, def, true);
    return def;
  }
  logged(key, v, false);
  return v;
}

std::string Config::required(const std::string& key, const std::string& what_it_is) {
  const std::string v = props_->getProperty(key);
  if (v.empty())
    throw ConfigError("missing config key '" + key + "' (" + what_it_is + ") in " + source_);
  logged(key, v, false);
  return v;
}

int Config::integer(const std::string& key, int def) {
  const std::string v = props_->getProperty(key);
  if (v.empty()) {
    logged(key, std::to_string(def), true);
    return def;
  }
  try {
    size_t used = 0;
    const long x = std::stol(v, &used);
    if (used != v.size() || x < INT32_MIN || x > INT32_MAX) throw std::invalid_argument(v);
    logged(key, v, false);
    return int(x);
  } catch (const std::exception&) {
    throw ConfigError("config key '" + key + "' in " + source_ + " must be an integer, got '" + v + "'");
  }
}

double Config::number(const std::string& key, double def) {
  const std::string v = props_->getProperty(key);
  if (v.empty()) {
    logged(key, cat(def), true);
    return def;
  }
  try {
    size_t used = 0;
    const double x = std::stod(v, &used);
    if (used != v.size() || !std::isfinite(x)) throw std::invalid_argument(v);
    logged(key, v, false);
    return x;
  } catch (const std::exception&) {
    throw ConfigError("config key '" + key + "' in " + source_ + " must be a finite number, got '" + v + "'");
  }
}

bool Config::flag(const std::string& key, bool def) {
  const std::string v = props_->getProperty(key);
  if (v.empty()) {
    logged(key, def ? "true" : "false", true);
    return def;
  }
  if (v == "1" || v == "true" || v == "yes" || v == "on") {
    logged(key, v, false);
    return true;
  }
  if (v == "0" || v == "false" || v == "no" || v == "off") {
    logged(key, v, false);
    return false;
  }
  throw ConfigError("config key '" + key + "' in " + source_ + " must be true or false, got '" + v + "'");
}

std::string Config::path(const std::string& key, const std::string& def) {
  std::string v = str(key, def);
  if (v.empty() || v[0] == '/') return v;
  // Relative to the config file's folder, or to the working directory if it exists there.
  if (std::ifstream(v).good()) return v;
  return base_dir_ + "/" + v;
}

// ---------------- Backoff ----------------

double Backoff::fail() {
  delay_s_ = delay_s_ <= 0 ? 0.25 : std::min(max_s_, delay_s_ * 2);
  next_ = std::chrono::steady_clock::now() + std::chrono::microseconds(int64_t(delay_s_ * 1e6));
  return delay_s_;
}

// ---------------- CommonBehavior ----------------

namespace {

class CommonBehaviorI : public RoboCompCommonBehavior::CommonBehavior {
 public:
  explicit CommonBehaviorI(Component& c) : c_(c) {}
  int getPeriod(const Ice::Current&) override { return c_.period(); }
  void setPeriod(int period, const Ice::Current&) override {
    if (period < 1 || period > 3600000)
      throw Ice::UnknownUserException(__FILE__, __LINE__,
                                      "invalid argument period: must be 1..3600000 ms, got " + std::to_string(period));
    c_.setPeriod(period);
  }
  int timeAwake(const Ice::Current&) override { return int(c_.secondsAwake()); }
  void killYourSelf(const Ice::Current&) override {
    info("killYourSelf() called: shutting down");
    c_.shutdown();
  }
  RoboCompCommonBehavior::ParameterList getParameterList(const Ice::Current&) override {
    RoboCompCommonBehavior::ParameterList out;
    for (auto& [name, p] : c_.parameters()) out[name] = {p.editable, p.value, p.type};
    return out;
  }
  void setParameterList(RoboCompCommonBehavior::ParameterList l, const Ice::Current&) override {
    for (auto& [name, p] : l) {
      try {
        c_.setParameter(name, p.value);
      } catch (const std::exception& e) {
        throw Ice::UnknownUserException(__FILE__, __LINE__, "invalid parameter " + name + ": " + e.what());
      }
    }
  }
  void reloadConfig(const Ice::Current&) override { info("reloadConfig() called: parameters are live; nothing to reload"); }
  RoboCompCommonBehavior::State getState(const Ice::Current&) override {
    return c_.running() ? RoboCompCommonBehavior::State::Running : RoboCompCommonBehavior::State::Starting;
  }

 private:
  Component& c_;
};

// Turns "prog file.conf --A.B=c" into Ice-style arguments.
Ice::StringSeq normaliseArgs(int argc, char* argv[], std::string& config_file) {
  Ice::StringSeq args;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--Ice.Config=", 0) == 0) {
      config_file = a.substr(13);
    } else if (a.rfind("--", 0) != 0 && config_file.empty()) {
      config_file = a;
      continue;
    }
    args.push_back(a);
  }
  return args;
}

}  // namespace

// ---------------- Component ----------------

Component::Component(std::string name, int argc, char* argv[]) : name_(std::move(name)) {
  setLogName(name_);
  std::string config_file;
  Ice::StringSeq args = normaliseArgs(argc, argv, config_file);
  if (config_file.empty())
    throw ConfigError("no config file: start as '" + name_ + " --Ice.Config=etc/" + name_ + ".conf' (or a bare path)");
  if (!std::ifstream(config_file).good())
    throw ConfigError("cannot read config file '" + config_file + "'");

  auto defaults = Ice::createProperties();
  // Whole sweeps and images fit in one message; larger ones are refused, not allocated.
  defaults->setProperty("Ice.MessageSizeMax", "65536");
  defaults->setProperty("Ice.ThreadPool.Server.Size", "1");
  defaults->setProperty("Ice.ThreadPool.Server.SizeMax", "8");
  defaults->setProperty("Ice.ThreadPool.Client.SizeMax", "4");
  defaults->setProperty("Ice.Default.Host", "127.0.0.1");
  defaults->setProperty("Ice.Warn.Connections", "0");
  // Component keys share their adapter's prefix (Laser3D.Driver beside Laser3D.Endpoints).
  defaults->setProperty("Ice.Warn.UnknownProperties", "0");
  defaults->setProperty("Ice.Default.Timeout", "5000");
  Ice::InitializationData init;
  try {
    init.properties = Ice::createProperties(args, defaults);
    init.properties->load(config_file);
    // Command-line --Key=Value overrides win over the file.
    for (const std::string& a : args) {
      if (a.rfind("--", 0) != 0) continue;
      const auto eq = a.find('=');
      const std::string key = a.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
      if (key == "Ice.Config" || key.empty()) continue;
      init.properties->setProperty(key, eq == std::string::npos ? "1" : a.substr(eq + 1));
    }
    // `Include = a.conf, b.conf`: more property files (relative to this one) for keys not set yet.
    const std::string includes = init.properties->getProperty("Include");
    const auto slash = config_file.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : config_file.substr(0, slash);
    std::istringstream list(includes);
    std::string inc;
    while (std::getline(list, inc, ',')) {
      inc.erase(0, inc.find_first_not_of(" \t"));
      inc.erase(inc.find_last_not_of(" \t") + 1);
      if (inc.empty()) continue;
      const std::string path = inc[0] == '/' ? inc : dir + "/" + inc;
      if (!std::ifstream(path).good())
        throw ConfigError("cannot read '" + path + "' (Include in " + config_file + ")");
      auto extra = Ice::createProperties();
      extra->load(path);
      for (auto& [k, v] : extra->getPropertiesForPrefix(""))
        if (init.properties->getProperty(k).empty()) init.properties->setProperty(k, v);
    }
  } catch (const Ice::Exception& e) {
    throw ConfigError("cannot load config file '" + config_file + "': " + describe(e));
  }
  communicator_ = Ice::initialize(init);
  config_ = std::make_unique<Config>(communicator_->getProperties(), config_file);
  started_ = std::chrono::steady_clock::now();

}

Component::~Component() {
  shutdown();
  if (compute_thread_.joinable()) compute_thread_.join();
  if (maintenance_thread_.joinable()) maintenance_thread_.join();
  try {
    communicator_->destroy();
  } catch (...) {
  }
}

Ice::ObjectAdapterPtr Component::adapter(const std::string& name) {
  auto it = adapters_.find(name);
  if (it != adapters_.end()) return it->second;
  const std::string key = name + ".Endpoints";
  const std::string ep = config_->required(key, "the endpoints to serve " + name + " on, e.g. 'tcp -h 127.0.0.1 -p 10000'");
  Ice::ObjectAdapterPtr a;
  try {
    a = communicator_->createObjectAdapterWithEndpoints(name, ep);
  } catch (const Ice::Exception& e) {
    throw ConfigError("cannot serve " + name + " on '" + ep + "' (" + key + " in " + config_->source() + "): " +
                      describe(e));
  }
  adapters_[name] = a;
  return a;
}

Ice::ObjectPrxPtr Component::proxy(const std::string& key, const std::string& hint) {
  const std::string s = config_->required(key, hint);
  try {
    auto p = communicator_->stringToProxy(s);
    if (!p) throw ConfigError("config key '" + key + "' is empty");
    return p;
  } catch (const Ice::Exception& e) {
    throw ConfigError("config key '" + key + "' in " + config_->source() + " is not a valid proxy '" + s +
                      "': " + describe(e));
  }
}

void Component::setCompute(std::function<void()> fn, int period_ms) {
  compute_ = std::move(fn);
  if (period_ms > 0) period_ms_ = period_ms;
}

void Component::setPeriod(int ms) {
  period_ms_ = std::max(1, ms);
  info("period set to ", ms, " ms");
  cv_.notify_all();
}

void Component::addMaintenance(std::function<void()> fn) {
  std::lock_guard<std::mutex> lock(mutex_);
  maintenance_.push_back(std::move(fn));
}

void Component::addParameter(const std::string& name, ParameterDef def) {
  std::lock_guard<std::mutex> lock(mutex_);
  params_[name] = std::move(def);
}

std::map<std::string, ParameterDef> Component::parameters() {
  std::lock_guard<std::mutex> lock(mutex_);
  return params_;
}

void Component::setParameter(const std::string& name, const std::string& value) {
  std::function<void(const std::string&)> setter;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = params_.find(name);
    if (it == params_.end()) throw std::invalid_argument("no such parameter");
    if (!it->second.editable || !it->second.set) throw std::invalid_argument("parameter is read-only");
    setter = it->second.set;
  }
  setter(value);
  std::lock_guard<std::mutex> lock(mutex_);
  params_[name].value = value;
}

double Component::secondsAwake() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
}

bool Component::sleepFor(double s) {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, std::chrono::microseconds(int64_t(s * 1e6)), [this] { return stopping_.load(); });
}

Peer& Component::peer(const std::string& what, const std::string& hint) {
  std::lock_guard<std::mutex> lock(mutex_);
  peers_.push_back(std::make_unique<Peer>(name_, what, hint));
  if (stopping_) peers_.back()->shuttingDown();
  return *peers_.back();
}

Peer& devicePeer(Component& c, const std::string& what, const std::string& driver_key,
                 const std::function<std::string()>& device_hint) {
  const bool sim = c.config().str(driver_key, "sim") == "sim";
  return c.peer(what, sim ? "start the simulator (tools/rc run simulator)" : device_hint());
}

void Component::shutdown() {
  if (stopping_.exchange(true)) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& p : peers_) p->shuttingDown();
  }
  cv_.notify_all();
  try {
    communicator_->shutdown();
  } catch (...) {
  }
}

void Component::computeLoop() {
  auto next = std::chrono::steady_clock::now();
  while (!stopping_) {
    if (compute_) {
      try {
        compute_();
      } catch (const std::exception& e) {
        error("compute: ", describe(e));
      }
    }
    next += std::chrono::milliseconds(period_ms_.load());
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;  // late: do not try to catch up
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_until(lock, next, [this] { return stopping_.load(); });
  }
}

void Component::maintenanceLoop() {
  while (!stopping_) {
    std::vector<std::function<void()>> tasks;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      tasks = maintenance_;
    }
    for (auto& t : tasks) {
      try {
        t();
      } catch (const std::exception& e) {
        warn("maintenance: ", describe(e));
      }
    }
    sleepFor(0.25);
  }
}

int Component::run() {
  auto cb = std::make_shared<CommonBehaviorI>(*this);
  adapter("CommonBehavior")->add(cb, Ice::stringToIdentity("commonbehavior"));
  for (auto& [n, a] : adapters_) {
    a->activate();
    std::string eps;
    for (auto& e : a->getEndpoints()) eps += (eps.empty() ? "" : ", ") + e->toString();
    info("serving ", n, " on ", eps);
  }
  running_ = true;
  compute_thread_ = std::thread([this] { computeLoop(); });
  maintenance_thread_ = std::thread([this] { maintenanceLoop(); });
  info("running (period ", period_ms_.load(), " ms)");
  communicator_->waitForShutdown();
  stopping_ = true;
  cv_.notify_all();
  compute_thread_.join();
  maintenance_thread_.join();
  info("stopped");
  return 0;
}

// ---------------- devices ----------------

void runDevice(Component& c, Peer& peer, const std::function<void()>& open, const std::function<void()>& step,
               const std::function<void(const std::string&)>& on_failed) {
  Backoff backoff(5.0);
  bool is_open = false;
  std::string last_error;
  auto failed = [&](const std::string& msg) {
    peer.failed(msg);
    if (on_failed) on_failed(msg);
  };
  while (!c.stopping()) {
    if (!is_open) {
      if (!backoff.due()) {
        c.sleepFor(0.05);
        continue;
      }
      try {
        open();
        is_open = true;
        backoff.succeed();
        last_error.clear();
        peer.attached();
      } catch (const std::exception& e) {
        const double d = backoff.fail();
        const std::string msg = describe(e);
        if (msg != last_error) warn(msg, "; retrying every ", d, "..5 s");
        last_error = msg;
        failed(msg);
      }
      continue;
    }
    try {
      step();
    } catch (const std::exception& e) {
      const std::string msg = describe(e);
      warn(peer.what(), " failed: ", msg, "; reconnecting");
      last_error = msg;
      failed(msg);
      is_open = false;
      backoff.fail();
    }
  }
}

// ---------------- helpers ----------------

std::string describe(const std::exception& e) {
  if (auto ie = dynamic_cast<const Ice::Exception*>(&e)) {
    std::ostringstream o;
    o << ie->ice_id();
    if (auto ue = dynamic_cast<const Ice::UnknownException*>(&e)) o << ": " << ue->unknown;
    if (auto se = dynamic_cast<const Ice::SyscallException*>(&e))
      if (se->error) o << " (" << std::strerror(se->error) << ")";
    std::string s = o.str();
    if (!s.empty() && s.rfind("::", 0) == 0) s = s.substr(2);
    return s;
  }
  return e.what();
}

void keepLargeBuffers() {
  // Allocations up to 256 MiB come from the heap and freed memory is not trimmed.
  // One malloc arena for the whole process (called before any thread starts): with glibc's
  // default of one arena per thread, every thread Ice's pools add under load (a backlog after a
  // stall, a reconnection) gets an arena of its own that keeps its peak, since the trim threshold
  // below never gives it back and the other threads do not reuse it. Measured on fusion (SIGSTOP
  // 10 s twice, 160 s runs, malloc_stats): default, 11 arenas holding 737 MB for 424 MB in use,
  // RSS 487 -> 682 MB; one arena, 485 MB for 428 MB, each stall adding nothing. Small
  // allocations still go through each thread's tcache without the arena lock.
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
  mallopt(M_TOP_PAD, 16 * 1024 * 1024);
}

namespace {
// The component the signal thread shuts down. The mutex keeps it alive while the signal thread is
// inside shutdown(): without it, the main thread could destroy the communicator under that call
// (ThreadSanitizer: a mutex destroyed while locked, on SIGTERM).
std::mutex g_component_mutex;
Component* g_component = nullptr;
struct ComponentRegistration {
  explicit ComponentRegistration(Component* c) {
    std::lock_guard<std::mutex> lock(g_component_mutex);
    g_component = c;
  }
  ~ComponentRegistration() {
    std::lock_guard<std::mutex> lock(g_component_mutex);
    g_component = nullptr;
  }
};
}  // namespace

int runMain(const std::string& name, int argc, char* argv[], const std::function<int(Component&)>& body) {
  setLogName(name);
  keepLargeBuffers();
  // Signals are handled on a dedicated thread so that shutdown never runs inside a handler.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  try {
    Component c(name, argc, argv);
    ComponentRegistration registration(&c);
    std::thread watcher([set]() mutable {
      int sig = 0;
      while (sigwait(&set, &sig) == 0) {
        std::lock_guard<std::mutex> lock(g_component_mutex);
        if (g_component) {
          info("signal ", sig, ": shutting down");
          g_component->shutdown();
        }
        return;
      }
    });
    watcher.detach();
    return body(c);
  } catch (const ConfigError& e) {
    error(e.what());
    return 2;
  } catch (const std::exception& e) {
    error("fatal: ", describe(e));
    return 1;
  }
}

}  // namespace rc::runtime

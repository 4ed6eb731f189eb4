#include <rc/deploy/controller.hpp>

#include <rc/deploy/probe.hpp>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <thread>

namespace rc::deploy {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string secs(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f s", s);
  return b;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

std::string timestamp() {
  char b[64];
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M:%S", &tm);
  return b;
}

void sleepFor(double s) { std::this_thread::sleep_for(std::chrono::microseconds(long(s * 1e6))); }

}  // namespace

std::string formatDuration(long long s) {
  char b[64];
  if (s < 0) s = 0;
  if (s >= 3600)
    std::snprintf(b, sizeof b, "%lldh%02lldm%02llds", s / 3600, s / 60 % 60, s % 60);
  else if (s >= 60)
    std::snprintf(b, sizeof b, "%lldm%02llds", s / 60, s % 60);
  else
    std::snprintf(b, sizeof b, "%llds", s);
  return b;
}

Controller::Controller(Deployment deployment, Options options, Say out, Say err)
    : d_(std::move(deployment)),
      o_(std::move(options)),
      out_(std::move(out)),
      err_(std::move(err)),
      run_(o_.out_dir.empty() ? o_.paths.root + "/out" : o_.out_dir),
      probe_(new Probe(std::max(50, int(o_.ping_timeout_s * 1000)))) {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  const std::string h = host;
  local_names_ = {"", "localhost", "127.0.0.1", "::1", h, h.substr(0, h.find('.'))};
  for (const auto& n : o_.hosts) local_names_.insert(n);
}

Controller::~Controller() = default;

bool Controller::isLocal(const Component& c) const { return local_names_.count(trim(c.host)) > 0; }

std::string Controller::endpoint(const Component& c) const { return trim(c.endpoint); }

std::string Controller::lockPath() const { return run_.out() + "/run/supervisor.lock"; }

std::optional<int> Controller::supervisor() const { return PidLock::holder(lockPath()); }

void Controller::reap() {
  for (const auto& [pid, status] : reapChildren()) exits_[pid] = status;
}

std::string Controller::exitOf(int pid) {
  reap();
  auto it = exits_.find(pid);
  if (it == exits_.end()) return "";
  const std::string s = describeWaitStatus(it->second);
  exits_.erase(it);
  return s;
}

std::optional<ProcessRecord> Controller::running(const std::string& alias) {
  reap();
  auto r = run_.read(alias);
  if (r && alive(*r)) return r;
  if (r) run_.remove(alias);
  return std::nullopt;
}

Controller::Started Controller::start(const Component& c) {
  run_.ensure();
  const std::string log = run_.logPath(c.alias);
  const std::string dir = resolvePath(c.working_dir, o_.paths);
  {
    std::ofstream f(log, std::ios::app);
    f << "\n--- rc-deploy " << timestamp() << ": starting " << c.alias << " in " << dir << ": " << c.up_command << "\n";
  }
  Started s;
  s.log_from = fileSize(log);
  s.record = spawn({c.up_command, dir, log, {{"RC_ROOT", o_.paths.root}, {"RC_BUILD_DIR", o_.paths.build_dir}}});
  run_.write(c.alias, s.record);
  return s;
}

std::string Controller::logTail(const std::string& alias, long long from) const {
  const std::string path = run_.logPath(alias);
  const auto lines = tailLines(path, o_.log_lines, from);
  if (lines.empty()) return "\n  (nothing in its log " + path + ")";
  std::string s = "\n  last lines of " + path + ":";
  for (const auto& l : lines) s += "\n  | " + l;
  return s;
}

bool Controller::waitGone(const ProcessRecord& r, double seconds) {
  const auto t0 = Clock::now();
  for (;;) {
    reap();
    if (!alive(r)) return true;
    if (since(t0) >= seconds) return false;
    sleepFor(0.05);
  }
}

// ---------------- up ----------------

bool Controller::up(const std::vector<std::string>& aliases) {
  const auto order = d_.startOrder(aliases);
  run_.ensure();
  enum class S { Pending, Starting, Up, Failed };
  struct State {
    S s = S::Pending;
    Clock::time_point t0;
    std::optional<ProcessRecord> rec;
    long long from = 0;
  };
  std::map<std::string, State> st;
  std::vector<std::string> failed;
  auto fail = [&](const std::string& a, const std::string& msg) {
    st[a].s = S::Failed;
    failed.push_back(a);
    err_(a + ": " + msg);
  };
  for (;;) {
    bool busy = false;
    for (const std::string& a : order) {
      const Component& c = *d_.find(a);
      const std::string ep = endpoint(c);
      State& s = st[a];
      if (s.s == S::Pending) {
        std::string bad_dep;
        bool ready = true;
        for (const std::string& dep : c.dependencies) {
          if (st[dep].s == S::Failed && bad_dep.empty()) bad_dep = dep;
          if (st[dep].s != S::Up) ready = false;
        }
        if (!bad_dep.empty()) {
          fail(a, "not started: it depends on " + bad_dep + ", which did not come up");
          continue;
        }
        busy = true;
        if (!ready) continue;
        s.t0 = Clock::now();
        if (probe_->ping(ep)) {
          s.s = S::Up;
          out_(a + ": already running (answers on " + ep + ")");
          continue;
        }
        s.s = S::Starting;
        if (auto r = running(a)) {
          s.rec = r;
          s.from = fileSize(run_.logPath(a));
          out_(a + ": already started (pid " + std::to_string(r->pid) + "), waiting for it to answer");
        } else if (!isLocal(c)) {
          out_(a + ": runs on host '" + c.host + "', not started from here; waiting for it to answer on " + ep);
        } else if (trim(c.up_command).empty()) {
          out_(a + ": has no upCommand; waiting for it to answer on " + ep);
        } else {
          try {
            const Started started = start(c);
            s.rec = started.record;
            s.from = started.log_from;
            out_(a + ": started, pid " + std::to_string(started.record.pid) + " (log " + run_.logPath(a) + ")");
          } catch (const DeployError& e) {
            fail(a, std::string("cannot start: ") + e.what());
            continue;
          }
        }
      }
      if (s.s == S::Starting) {
        if (probe_->ping(ep)) {
          s.s = S::Up;
          out_(a + ": up, answers on " + ep + " after " + secs(since(s.t0)));
          continue;
        }
        if (s.rec && !alive(*s.rec)) {
          const std::string how = exitOf(s.rec->pid);
          run_.remove(a);
          fail(a, (how.empty() ? "exited" : "exited with " + how) + " before it answered on " + ep + logTail(a, s.from));
          continue;
        }
        if (since(s.t0) > o_.start_timeout_s) {
          fail(a, "did not answer on " + ep + " within " + secs(o_.start_timeout_s) +
                      (s.rec ? " (still running as pid " + std::to_string(s.rec->pid) + "; down stops it)" : "") +
                      (s.rec ? logTail(a, s.from) : ""));
          continue;
        }
        busy = true;
      }
    }
    if (!busy) break;
    if (stop_ && *stop_) {
      err_("up: interrupted");
      return false;
    }
    sleepFor(0.1);
  }
  if (failed.empty()) {
    out_("up: " + std::to_string(order.size()) + " of " + std::to_string(order.size()) + " up");
    return true;
  }
  std::string names;
  for (const auto& f : failed) names += (names.empty() ? "" : ", ") + f;
  err_("up: " + std::to_string(order.size() - failed.size()) + " of " + std::to_string(order.size()) +
       " up; did not come up: " + names);
  return false;
}

// ---------------- down ----------------

void Controller::stopSupervisor() {
  const auto pid = supervisor();
  if (!pid) return;
  out_("stopping the supervisor (pid " + std::to_string(*pid) + ") first, or it would restart what is stopped");
  kill(*pid, SIGTERM);
  const auto t0 = Clock::now();
  while (supervisor() && since(t0) < o_.grace_s) sleepFor(0.05);
  if (supervisor()) {
    kill(*pid, SIGKILL);
    sleepFor(0.2);
  }
}

bool Controller::runDownCommand(const Component& c) {
  const std::string log = run_.logPath(c.alias);
  const std::string dir = resolvePath(c.working_dir, o_.paths);
  {
    std::ofstream f(log, std::ios::app);
    f << "\n--- rc-deploy " << timestamp() << ": stopping " << c.alias << " in " << dir << ": " << c.down_command << "\n";
  }
  ProcessRecord r;
  try {
    r = spawn({c.down_command, dir, log, {{"RC_ROOT", o_.paths.root}, {"RC_BUILD_DIR", o_.paths.build_dir}}});
  } catch (const DeployError& e) {
    err_(c.alias + ": cannot run its downCommand: " + e.what());
    return false;
  }
  if (!waitGone(r, o_.grace_s)) {
    signalGroup(r, SIGKILL);
    waitGone(r, 1.0);
    err_(c.alias + ": its downCommand did not finish within " + secs(o_.grace_s) + "; killed it");
    return false;
  }
  const std::string how = exitOf(r.pid);
  out_(c.alias + ": ran its downCommand (" + (how.empty() ? "finished" : how) + ")");
  return true;
}

bool Controller::down(const std::vector<std::string>& aliases) {
  d_.startOrder(aliases);  // unknown aliases are an error
  const std::set<std::string> selected(aliases.begin(), aliases.end());
  auto order = d_.startOrder();
  std::reverse(order.begin(), order.end());
  stopSupervisor();
  bool ok = true;
  for (const std::string& a : order) {
    if (!selected.empty() && !selected.count(a)) continue;
    const Component& c = *d_.find(a);
    const std::string ep = endpoint(c);
    if (!isLocal(c)) {
      out_(a + ": runs on host '" + c.host + "', not stopped from here");
      continue;
    }
    const auto rec = running(a);
    const bool answers = !rec && probe_->ping(ep);
    if (!rec && !answers) {
      out_(a + ": not running");
      continue;
    }
    const auto t0 = Clock::now();
    if (!trim(c.down_command).empty()) {
      ok = runDownCommand(c) && ok;
      if (!rec) {
        while (probe_->ping(ep) && since(t0) < o_.grace_s) sleepFor(0.1);
        if (probe_->ping(ep)) {
          err_(a + ": still answers on " + ep + " after its downCommand");
          ok = false;
        } else {
          out_(a + ": stopped");
        }
        continue;
      }
      if (waitGone(*rec, o_.grace_s)) {
        run_.remove(a);
        out_(a + ": stopped after " + secs(since(t0)));
        continue;
      }
      out_(a + ": still running " + secs(o_.grace_s) + " after its downCommand");
    } else if (!rec) {
      err_(a + ": answers on " + ep + " but was not started by rc-deploy and has no downCommand: left running");
      ok = false;
      continue;
    }
    signalGroup(*rec, SIGTERM);
    if (waitGone(*rec, o_.grace_s)) {
      out_(a + ": stopped (SIGTERM to process group " + std::to_string(rec->pid) + ", " + secs(since(t0)) + ")");
    } else {
      signalGroup(*rec, SIGKILL);
      if (waitGone(*rec, 2.0)) {
        out_(a + ": did not stop within " + secs(o_.grace_s) + " of SIGTERM; killed (SIGKILL)");
      } else {
        err_(a + ": process group " + std::to_string(rec->pid) + " survives SIGKILL");
        ok = false;
        continue;
      }
    }
    exitOf(rec->pid);
    run_.remove(a);
  }
  return ok;
}

// ---------------- status ----------------

std::vector<ComponentStatus> Controller::status() {
  std::vector<ComponentStatus> out;
  for (const std::string& alias : d_.startOrder()) {
    const Component& c = *d_.find(alias);
    ComponentStatus s;
    s.alias = c.alias;
    s.host = c.host;
    s.endpoint = endpoint(c);
    s.local = isLocal(c);
    s.alive = probe_->ping(s.endpoint);
    std::optional<ProcessRecord> rec;
    if (s.local) rec = run_.read(c.alias);
    if (rec && !alive(*rec)) rec.reset();
    if (rec) s.pid = rec->pid;
    if (s.alive) {
      s.uptime_s = probe_->timeAwake(s.endpoint);
      if (!s.uptime_s && rec) {
        s.uptime_s = std::time(nullptr) - rec->started_unix_s;
        s.uptime_is_process_age = true;
      }
    }
    out.push_back(s);
  }
  return out;
}

// ---------------- supervise ----------------

bool Controller::supervise(const std::vector<std::string>& aliases, const std::atomic<bool>& stop) {
  run_.ensure();
  PidLock lock(lockPath());
  if (!lock.acquire()) {
    const auto other = supervisor();
    err_("another supervisor" + (other ? " (pid " + std::to_string(*other) + ")" : std::string()) +
         " already watches " + run_.out());
    return false;
  }
  const auto order = d_.startOrder(aliases);
  const std::atomic<bool>* interrupt = stop_;
  stop_ = &stop;
  out_("supervisor: pid " + std::to_string(getpid()) + ", watching every " + secs(o_.period_s) + ", at most " +
       std::to_string(o_.max_restarts) + " restarts per component");
  up(aliases);
  if (stop) {
    out_("supervisor: stopping; the components keep running (down stops them)");
    stop_ = interrupt;
    return true;
  }

  enum class K { Watch, Wait, Retry, GaveUp, Away };
  struct W {
    K k = K::Watch;
    std::optional<ProcessRecord> rec;  // none: started by someone else, watched by its endpoint
    long long from = 0;
    int restarts = 0;
    Clock::time_point t0, up_since, due;
    bool answered = false;
    bool noted = false;
  };
  std::map<std::string, W> ws;

  auto died = [&](const Component& c, W& w, const std::string& why) {
    if (w.rec) run_.remove(c.alias);
    w.rec.reset();
    if (w.k == K::Watch && since(w.up_since) >= o_.stable_s) w.restarts = 0;
    if (w.restarts >= o_.max_restarts) {
      w.k = K::GaveUp;
      out_(c.alias + ": " + why + "; restart limit reached (" + std::to_string(o_.max_restarts) +
           "): giving up on it");
      return;
    }
    const double delay = w.restarts == 0 ? 0.0 : std::min(o_.backoff_max_s, std::pow(2.0, w.restarts - 1));
    w.due = Clock::now() + std::chrono::microseconds(long(delay * 1e6));
    w.k = K::Retry;
    w.noted = false;
    out_(c.alias + ": " + why + "; restarting " + (delay == 0 ? std::string("now") : "in " + secs(delay)) +
         " (restart " + std::to_string(w.restarts + 1) + " of " + std::to_string(o_.max_restarts) + ")");
  };

  auto retry = [&](const Component& c, W& w) {
    const std::string& a = c.alias;
    if (Clock::now() < w.due) return;
    std::string missing;
    for (const std::string& dep : c.dependencies)
      if (!probe_->ping(endpoint(*d_.find(dep)))) missing += (missing.empty() ? "" : ", ") + dep;
    if (!missing.empty()) {
      if (!w.noted) out_(a + ": waiting for " + missing + " before restarting it");
      w.noted = true;
      return;
    }
    ++w.restarts;
    w.t0 = Clock::now();
    try {
      const Started s = start(c);
      w.rec = s.record;
      w.from = s.log_from;
      w.k = K::Wait;
      out_(a + ": restarted, pid " + std::to_string(s.record.pid) + " (restart " + std::to_string(w.restarts) + " of " +
           std::to_string(o_.max_restarts) + ")");
    } catch (const DeployError& e) {
      w.k = K::Wait;
      died(c, w, std::string("cannot start: ") + e.what());
    }
  };

  for (const std::string& a : order) {
    const Component& c = *d_.find(a);
    W& w = ws[a];
    const bool answers = probe_->ping(endpoint(c));
    if (!isLocal(c) || trim(c.up_command).empty()) {
      w.k = K::Away;
      w.answered = answers;
    } else if (auto r = running(a)) {
      w.rec = r;
      w.k = answers ? K::Watch : K::Wait;
      w.t0 = w.up_since = Clock::now();
      w.from = fileSize(run_.logPath(a));
    } else if (answers) {
      w.k = K::Watch;
      w.up_since = Clock::now();
    } else {
      w.k = K::Wait;  // so that died() counts it as a failed start
      died(c, w, "did not come up");
    }
  }

  while (!stop) {
    reap();
    for (const std::string& a : order) {
      const Component& c = *d_.find(a);
      const std::string ep = endpoint(c);
      W& w = ws[a];
      const K before = w.k;
      switch (w.k) {
        case K::Watch: {
          if (w.rec ? alive(*w.rec) : probe_->ping(ep)) break;
          std::string how = w.rec ? exitOf(w.rec->pid) : "stopped answering on " + ep;
          if (w.rec) how = "died: " + (how.empty() ? "process group " + std::to_string(w.rec->pid) + " is gone" : how);
          died(c, w, how);
          break;
        }
        case K::Wait: {
          if (probe_->ping(ep)) {
            w.k = K::Watch;
            w.up_since = Clock::now();
            out_(a + ": back up, answers on " + ep + " after " + secs(since(w.t0)));
          } else if (w.rec && !alive(*w.rec)) {
            const std::string how = exitOf(w.rec->pid);
            died(c, w, (how.empty() ? "exited" : "exited with " + how) + " before it answered" + logTail(a, w.from));
          } else if (since(w.t0) > o_.start_timeout_s) {
            if (w.rec) {
              signalGroup(*w.rec, SIGTERM);
              if (!waitGone(*w.rec, o_.grace_s)) signalGroup(*w.rec, SIGKILL);
            }
            died(c, w, "did not answer within " + secs(o_.start_timeout_s) + " (stopped it)");
          }
          break;
        }
        case K::Retry:
          retry(c, w);
          break;
        case K::Away: {
          const bool answers = probe_->ping(ep);
          if (answers != w.answered)
            out_(a + (answers ? ": answers again on " + ep
                              : ": does not answer on " + ep + " (" +
                                    (isLocal(c) ? std::string("no upCommand") : "runs on host '" + c.host + "'") +
                                    ": not restarted from here)"));
          w.answered = answers;
          break;
        }
        case K::GaveUp:
          break;
      }
      // A first restart is due at once: no need to wait for the next look.
      if (w.k == K::Retry && before != K::Retry) retry(c, w);
    }
    // Between looks, a child of ours that exits ends the wait at once (waitpid is cheap; a ping is not).
    const auto t0 = Clock::now();
    const size_t exited = exits_.size();
    while (!stop && since(t0) < o_.period_s) {
      sleepFor(0.02);
      reap();
      if (exits_.size() > exited) break;
    }
  }
  out_("supervisor: stopping; the components keep running (down stops them)");
  stop_ = interrupt;
  return true;
}

}  // namespace rc::deploy

#pragma once
// Bringing a deployment up and down, reporting its state, and supervising it: what
// `tools/rc up|down|status|supervise FILE` do, as a library the manager GUI reuses.
//
// Only the commands written in the deployment file are run (through /bin/sh, in the component's
// working directory); nothing else ever becomes a shell command. Aliases name the files under
// the output directory and are checked for that (Deployment::problems).
#include <rc/deploy/deployment.hpp>
#include <rc/deploy/process.hpp>

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace rc::deploy {

class Probe;

struct Options {
  Paths paths = Paths::fromEnvironment();
  std::string out_dir;             // logs/ and run/ go here; "" = <root>/out
  std::vector<std::string> hosts;  // names this machine answers to, besides localhost, 127.0.0.1, ::1, its hostname
  double ping_timeout_s = 0.3;     // one ice_ping (connect + call)
  double start_timeout_s = 20;     // from start to the first answer, then it did not come up
  double grace_s = 5;              // down: SIGTERM, then SIGKILL after this; also how long a downCommand may take
  double period_s = 0.5;           // supervise: how often it looks
  int max_restarts = 5;            // supervise: restarts per component before it gives up on it
  double backoff_max_s = 30;       // supervise: restarts wait 0, 1, 2, 4 ... s, at most this
  double stable_s = 60;            // supervise: up this long, and the count and back-off start afresh
  int log_lines = 15;              // lines of a failed component's log to show
};

struct ComponentStatus {
  std::string alias;
  std::string host;  // "" = this machine
  std::string endpoint;
  bool local = true;                 // started and stopped from this machine
  bool alive = false;                // answered ice_ping
  std::optional<long long> uptime_s; // CommonBehavior.timeAwake, else the age of the process we started
  bool uptime_is_process_age = false;
  std::optional<int> pid;            // the process group rc-deploy started, while it runs
};

class Controller {
 public:
  // Messages are whole lines (some span several, e.g. a log's tail), without a trailing newline.
  using Say = std::function<void(const std::string&)>;
  Controller(Deployment deployment, Options options, Say out, Say err);
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  const Deployment& deployment() const { return d_; }
  const Options& options() const { return o_; }
  const RunDir& runDir() const { return run_; }
  bool isLocal(const Component& c) const;

  // Starts `aliases` (all if empty) and what they depend on, each once its dependencies answer,
  // and waits until each answers. Components that answer already, or whose recorded process
  // still runs, are left alone. False if any did not come up (its log's tail is reported).
  bool up(const std::vector<std::string>& aliases = {});

  // Stops `aliases` (all if empty) in reverse start order: the downCommand if there is one, else
  // SIGTERM to the process group up started, SIGKILL after the grace period. A supervisor
  // watching the same output directory is stopped first. False if something is left running.
  bool down(const std::vector<std::string>& aliases = {});

  // While *flag is true, a pending up() gives up waiting and returns false ("up: interrupted"):
  // the manager GUI sets it when its window closes. nullptr (the default) = never.
  void setInterrupt(const std::atomic<bool>* flag) { stop_ = flag; }

  // Every component of the file, in start order.
  std::vector<ComponentStatus> status();

  // The pid of the supervisor watching this output directory, if one runs.
  std::optional<int> supervisor() const;

  // up(), then every period: a component that died is started again once its dependencies
  // answer, after a back-off, at most max_restarts times. Returns when `stop` turns true (the
  // components keep running), or false at once if another supervisor watches this directory.
  bool supervise(const std::vector<std::string>& aliases, const std::atomic<bool>& stop);

 private:
  struct Started {
    ProcessRecord record;
    long long log_from = 0;  // where this run's output starts in the log
  };
  std::string endpoint(const Component& c) const;
  std::optional<ProcessRecord> running(const std::string& alias);  // forgets a stale record
  Started start(const Component& c);
  std::string logTail(const std::string& alias, long long from) const;
  std::string exitOf(int pid);  // how a child of ours ended, if we reaped it
  void reap();
  bool waitGone(const ProcessRecord& r, double seconds);
  bool runDownCommand(const Component& c);
  void stopSupervisor();
  std::string lockPath() const;

  Deployment d_;
  Options o_;
  Say out_, err_;
  RunDir run_;
  std::unique_ptr<Probe> probe_;
  std::set<std::string> local_names_;
  std::map<int, int> exits_;  // pid -> wait status of reaped children
  const std::atomic<bool>* stop_ = nullptr;  // setInterrupt, or supervise's stop: ends a pending up() early
};

// "3h02m07s", "4m05s", "12s".
std::string formatDuration(long long seconds);

}  // namespace rc::deploy

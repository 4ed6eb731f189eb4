#pragma once
// Shared by the manager GUI tests: free ports, a frozen Ice peer, and a watch on the GUI thread.
#include <Ice/Ice.h>
#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <QElapsedTimer>
#include <QObject>
#include <QString>
#include <QTemporaryDir>
#include <QtGlobal>
#include <QStringList>
#include <QThread>
#include <QTimer>
#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <random>
#include <stdexcept>
#include <string>
#include <atomic>
#include <functional>
#include <mutex>
#include <vector>

namespace rc::guitest {

// Ports nobody listens on now, all different, taken as tests/integration/rcharness.py takes them:
// from below Linux's ephemeral range (a port from bind(0), once closed, can go to any process's
// next outgoing connection), each reserved by a file in $TMPDIR/rc-test-ports so that tests run
// side by side never share one; a reservation older than an hour is taken over.
inline bool reservePort(const std::string& dir, int port) {
  const std::string mark = dir + "/" + std::to_string(port);
  auto create = [&] {
    const int fd = ::open(mark.c_str(), O_CREAT | O_EXCL | O_WRONLY, 0644);
    if (fd < 0) return false;
    ::close(fd);
    return true;
  };
  if (create()) return true;
  struct stat st {};
  if (::stat(mark.c_str(), &st) != 0 || ::time(nullptr) - st.st_mtime < 3600) return false;
  const std::string stale = mark + ".stale." + std::to_string(::getpid());
  if (::rename(mark.c_str(), stale.c_str()) != 0) return false;
  ::unlink(stale.c_str());
  return create();
}

inline std::vector<int> freePorts(int n) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string dir = std::string(tmp && *tmp ? tmp : "/tmp") + "/rc-test-ports";
  ::mkdir(dir.c_str(), 0777);
  std::random_device rd;
  std::mt19937 rng(rd());
  std::uniform_int_distribution<int> pick(20000, 31999);
  std::vector<int> ports;
  for (int tries = 0; tries < 200 * n && static_cast<int>(ports.size()) < n; ++tries) {
    const int port = pick(rng);
    if (std::find(ports.begin(), ports.end(), port) != ports.end() || !reservePort(dir, port)) continue;
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<uint16_t>(port));
    const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    ::close(fd);
    if (ok) ports.push_back(port);
  }
  if (static_cast<int>(ports.size()) < n) throw std::runtime_error("no free test ports in 20000-31999 (" + dir + ")");
  return ports;
}

// The test's working folder: the runner's RC_GUI_TEST_DIR (it cleans that up after a crash), else
// a fresh temporary one kept for the process; empty if none could be made.
inline QString testDir() {
  const QString d = qEnvironmentVariable("RC_GUI_TEST_DIR");
  if (!d.isEmpty()) return d;
  static QTemporaryDir tmp;
  return tmp.isValid() ? tmp.path() : QString();
}

inline QString ep(int port) { return QString("tcp -h 127.0.0.1 -p %1").arg(port); }

// One component of an rcmanager XML deployment, run from $RC_ROOT.
inline QString node(const QString& alias, const QString& endpoint, const QStringList& deps, const QString& cmd,
             const QString& config, double x, double y) {
  QString s = QString(" <node alias=\"%1\" endpoint=\"%2\">\n").arg(alias, endpoint.toHtmlEscaped());
  for (const auto& d : deps) s += QString("  <dependence alias=\"%1\" />\n").arg(d);
  s += QString(
           "  <workingDir path=\"$RC_ROOT\" />\n  <upCommand command=\"%1\" />\n  <downCommand command=\"\" />\n"
           "  <configFile path=\"%2\" />\n  <xpos value=\"%3\" />\n  <ypos value=\"%4\" />\n"
           "  <radius value=\"10.0\" />\n </node>\n")
           .arg(cmd.toHtmlEscaped(), config)
           .arg(x)
           .arg(y);
  return s;
}

// The deployment's command lines (as the rcmanager XML holds them) for a simulator with the test
// box and a Robex base, and for laser3d, thermalcamera and differentialrobot attached to it.
inline QString simulatorCommand(int sim, int sim_cb) {
  return QString(
             "$RC_BUILD_DIR/bin/simulator etc/simulator.conf '--Simulator.Endpoints=%1' "
             "'--CommonBehavior.Endpoints=%2' --Simulator.Scene=scenes/test-box.scene "
             "--Simulator.Camera.Enabled=false --Simulator.Robot=robex")
      .arg(ep(sim), ep(sim_cb));
}
inline QString laser3dCommand(int l3d, int l3dx, int l3d_cb, const QString& topic, int sim) {
  return QString(
             "$RC_BUILD_DIR/bin/laser3d etc/laser3d.conf '--Laser3D.Endpoints=%1' "
             "'--Laser3DExt.Endpoints=%2' '--CommonBehavior.Endpoints=%3' "
             "'--TopicManager.Proxy=%4' '--SimLaserProxy=simlaser:%5' "
             "'--SimActuatorProxy=simactuator:%5'")
      .arg(ep(l3d), ep(l3dx), ep(l3d_cb), topic, ep(sim));
}
inline QString thermalCommand(int th, int th_cb, const QString& topic, int sim) {
  return QString(
             "$RC_BUILD_DIR/bin/thermalcamera etc/thermalcamera.conf "
             "'--ThermalCamera.Endpoints=%1' '--CommonBehavior.Endpoints=%2' "
             "'--TopicManager.Proxy=%3' '--SimThermalProxy=simthermal:%4'")
      .arg(ep(th), ep(th_cb), topic, ep(sim));
}
inline QString baseCommand(int dr, int gb, int dr_cb, const QString& topic, int sim) {
  return QString(
             "$RC_BUILD_DIR/bin/differentialrobot etc/differentialrobot.conf "
             "'--DifferentialRobot.Endpoints=%1' '--GenericBase.Endpoints=%2' "
             "'--CommonBehavior.Endpoints=%3' '--TopicManager.Proxy=%4' '--SimBaseProxy=simbase:%5'")
      .arg(ep(dr), ep(gb), ep(dr_cb), topic, ep(sim));
}

// An Ice peer that accepts every connection and every request, for any identity and operation,
// and never answers (asynchronous dispatch whose reply is never sent): a component frozen in a
// call. A client waits for its invocation timeout: 2 s for the manager's sensor and
// CommonBehavior clients (4 x 500 ms), 8 s for its map client, the probe's 300 ms.
class FrozenPeer {
 public:
  FrozenPeer() {
    Ice::InitializationData init;
    init.properties = Ice::createProperties();
    init.properties->setProperty("Ice.Warn.Connections", "0");
    init.properties->setProperty("Ice.Warn.Dispatch", "0");
    ic_ = Ice::initialize(init);
    adapter_ = ic_->createObjectAdapterWithEndpoints("Frozen", "tcp -h 127.0.0.1");
    servant_ = std::make_shared<Servant>();
    adapter_->addDefaultServant(servant_, "");
    adapter_->activate();
    port_ = std::dynamic_pointer_cast<Ice::TCPEndpointInfo>(adapter_->getEndpoints().front()->getInfo())->port;
  }
  ~FrozenPeer() {
    // The held requests count as dispatches in progress, which destroy() would wait for: end them.
    std::vector<std::function<void(std::exception_ptr)>> held;
    {
      std::lock_guard<std::mutex> lock(servant_->m);
      held.swap(servant_->held);
    }
    for (auto& e : held) e(std::make_exception_ptr(Ice::UnknownException(__FILE__, __LINE__, "frozen peer closing")));
    ic_->destroy();
  }
  int port() const { return port_; }
  int calls() const { return servant_->calls.load(); }

 private:
  struct Servant : Ice::BlobjectAsync {
    std::mutex m;
    std::vector<std::function<void(std::exception_ptr)>> held;  // answered only when the peer closes
    std::atomic<int> calls{0};
    void ice_invokeAsync(std::vector<Ice::Byte>, std::function<void(bool, const std::vector<Ice::Byte>&)>,
                         std::function<void(std::exception_ptr)> error, const Ice::Current&) override {
      std::lock_guard<std::mutex> lock(m);
      held.push_back(std::move(error));  // the caller waits
      ++calls;
    }
  };
  Ice::CommunicatorPtr ic_;
  Ice::ObjectAdapterPtr adapter_;
  std::shared_ptr<Servant> servant_;
  int port_ = 0;
};

// The longest gap between two turns of the GUI thread's event loop, seen by a 10 ms timer on it.
//
// Why the bound the tests use (kStallBoundMs) is 1000 ms, and why it is not flaky: the manager's
// GUI thread only paints and hands queued signals on; every remote call runs on a worker thread,
// which the tests check exactly with rc::gui::remoteCallsOnGuiThread() (counted by an Ice
// observer, no clock involved). The timing check is the second line: a call that did block the
// GUI thread on the frozen peer would hold it for its invocation timeout, 2000 ms or more, twice
// the bound; while a runnable thread on a loaded 2-core machine waits for a core for tens of
// milliseconds (the scheduler's latency grows with the run queue: ~3 ms per runnable task), so
// even a load of 8-10 and a build beside it stay well under 1000 ms. A control thread with the
// same timer and nothing else to do is watched alongside: its gap is printed with the GUI's, so a
// failing run shows whether the whole machine stalled (both high) or the GUI thread did (only it).
constexpr qint64 kStallBoundMs = 1000;

class StallWatch : public QObject {
 public:
  StallWatch() {
    connect(&timer_, &QTimer::timeout, this, [this] { worst_ = std::max(worst_, since_.restart()); });
    timer_.setInterval(10);
    control_thread_.start();
    control_ = new Control;
    control_->moveToThread(&control_thread_);
    QMetaObject::invokeMethod(control_, [c = control_] { c->begin(); }, Qt::QueuedConnection);
  }
  ~StallWatch() override {
    control_->deleteLater();  // thread-safe; run when its thread finishes at the latest
    control_thread_.quit();
    control_thread_.wait();
  }
  void start() {
    worst_ = 0;
    control_->worst = 0;
    since_.start();
    timer_.start();
  }
  void stop() { timer_.stop(); }
  // The longest gap so far; restarted by start().
  qint64 worst() const { return worst_; }
  qint64 controlWorst() const { return control_->worst.load(); }

 private:
  struct Control : QObject {
    QTimer* t = nullptr;
    QElapsedTimer since;
    std::atomic<qint64> worst{0};
    void begin() {
      t = new QTimer(this);
      t->setInterval(10);
      since.start();
      connect(t, &QTimer::timeout, this, [this] {
        const qint64 g = since.restart();
        if (g > worst.load()) worst = g;
      });
      t->start();
    }
  };
  QTimer timer_;
  QElapsedTimer since_;
  qint64 worst_ = 0;
  QThread control_thread_;
  Control* control_ = nullptr;
};

}  // namespace rc::guitest

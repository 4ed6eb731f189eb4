// The manager GUI's actions in every state of the components (issue 17 §1), under Xvfb
// (tests/gui/run_under_xvfb.sh). A deployment of real processes on free ports (rcnode, the
// simulator with a moving base, laser3d, thermalcamera, differentialrobot) plus "ghost", a frozen
// Ice peer that takes every call and never answers; the camera and fused-map views point at it.
// In each state -- never started, attached and idle, streaming, the simulator killed (hardware
// gone), rcnode down, while stopping, and the window closing while a Start waits -- the test
// drives Start, Stop, Restart, config edits (Save), CommonBehavior (refresh, set period, apply
// parameters) and the live views (the laser sweep), and checks:
//   - 0 crashes: the manager survives (this process), and the components it did not stop still answer;
//   - 0 hangs: no remote call ever runs on the GUI thread (counted exactly by an Ice observer), the
//     event loop never stalls beyond kStallBoundMs (gui_test_support.hpp says why that bound), and
//     closing the window while a Start waits returns at once instead of waiting the Start out;
//   - every refusal reaches the user as a clear line in the Control tab ("! ...", naming the
//     component and the reason: "not running (connection refused)", "hardware failed: ...").
#include <DifferentialRobot.h>
#include <Ice/Ice.h>
#include <signal.h>

#include <QApplication>
#include <QDir>
#include <QFile>
#include <QPlainTextEdit>
#include <QRegularExpression>
#include <QtTest>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <rc/deploy/process.hpp>

#include "gui_test_support.hpp"
#include "manager_window.hpp"

using rc::guitest::baseCommand;
using rc::guitest::ep;
using rc::guitest::node;
using rc::guitest::laser3dCommand;
using rc::guitest::simulatorCommand;
using rc::guitest::thermalCommand;

namespace {


}  // namespace

class TestManagerStates : public QObject {
  Q_OBJECT

 private slots:
  void initTestCase();
  void neverStarted();
  void attachedIdle();
  void streaming();
  void hardwareGone();
  void rcnodeDown();
  void whileStopping();
  void closingWhileStartWaits();
  void cleanupTestCase();

 private:
  // Waits until a line containing `text` appears in the Control tab after `from` characters.
  bool waitMessage(const QString& text, int from, int timeout_ms = 10000);
  int mark() const { return w_ ? w_->messages().size() : 0; }
  QString since(int from) const { return w_->messages().mid(from); }
  void checkGuiThread(const char* phase);
  bool allAlive(const QStringList& l) const {
    return std::all_of(l.begin(), l.end(), [&](const QString& a) { return w_->isAlive(a); });
  }
  bool noneAlive(const QStringList& l) const {
    return std::none_of(l.begin(), l.end(), [&](const QString& a) { return w_->isAlive(a); });
  }
  void killGroup(const QString& alias);
  void dumpOnFailure();

  QString dir_, file_, out_, laser_conf_;
  std::unique_ptr<rc::guitest::FrozenPeer> ghost_;
  std::unique_ptr<rc::guitest::StallWatch> watch_;
  std::unique_ptr<rc::gui::ManagerWindow> w_;
  QString drive_;
  int gui_calls0_ = 0;
  const QStringList components_{"rcnode", "simulator", "laser3d", "thermalcamera", "differentialrobot"};
};

bool TestManagerStates::waitMessage(const QString& text, int from, int timeout_ms) {
  QElapsedTimer t;
  t.start();
  while (t.elapsed() < timeout_ms) {
    if (since(from).contains(text)) return true;
    QTest::qWait(20);
  }
  std::printf("no message '%s' within %d ms; since the mark:\n%s\n", qPrintable(text), timeout_ms,
              qPrintable(since(from)));
  return false;
}

void TestManagerStates::checkGuiThread(const char* phase) {
  const int calls = rc::gui::remoteCallsOnGuiThread() - gui_calls0_;
  std::printf("%s: GUI thread longest stall %lld ms (control thread %lld ms), remote calls on it %d\n", phase,
              (long long)watch_->worst(), (long long)watch_->controlWorst(), calls);
  QVERIFY2(calls == 0, qPrintable("a remote call ran on the GUI thread: " + rc::gui::lastRemoteCallOnGuiThread()));
  QVERIFY2(watch_->worst() < rc::guitest::kStallBoundMs,
           qPrintable(QString("%1: the event loop stalled for %2 ms (control thread: %3 ms)")
                          .arg(phase)
                          .arg(watch_->worst())
                          .arg(watch_->controlWorst())));
  watch_->start();
}

void TestManagerStates::killGroup(const QString& alias) {
  const rc::deploy::RunDir run(out_.toStdString());
  const auto rec = run.read(alias.toStdString());
  QVERIFY2(rec, qPrintable("no run record for " + alias));
  QVERIFY(::kill(-rec->pid, SIGKILL) == 0);
}

void TestManagerStates::dumpOnFailure() {
  std::printf("controller messages:\n%s\n", qPrintable(w_->messages()));
  for (const auto& a : components_) {
    QFile log(out_ + "/logs/" + a + ".log");
    std::printf("--- %s alive=%d probe '%s'; log:\n%s\n", qPrintable(a), int(w_->isAlive(a)),
                qPrintable(w_->lastProbeError(a)),
                log.open(QIODevice::ReadOnly) ? log.readAll().right(2000).constData() : "(missing)");
  }
}

void TestManagerStates::initTestCase() {
  dir_ = rc::guitest::testDir();
  QVERIFY2(!dir_.isEmpty(), "no test folder (RC_GUI_TEST_DIR unset and no temporary folder)");
  const char* root = std::getenv("RC_ROOT");
  QVERIFY2(root && std::getenv("RC_BUILD_DIR"), "RC_ROOT and RC_BUILD_DIR must be set (CTest sets them)");
  out_ = dir_ + "/out";

  // The detector of GUI-thread calls can fire: one call from here (the GUI thread) to a closed port.
  {
    const int before = rc::gui::remoteCallsOnGuiThread();
    auto ic = rc::gui::makeClientCommunicator();
    try {
      ic->stringToProxy("x:" + ep(rc::guitest::freePorts(1)[0]).toStdString())->ice_timeout(300)->ice_ping();
    } catch (const Ice::Exception&) {
    }
    ic->destroy();
    QCOMPARE(rc::gui::remoteCallsOnGuiThread(), before + 1);
    QVERIFY(rc::gui::lastRemoteCallOnGuiThread().startsWith("ice_ping on x"));
    gui_calls0_ = rc::gui::remoteCallsOnGuiThread();
  }

  ghost_ = std::make_unique<rc::guitest::FrozenPeer>();
  const std::vector<int> p = rc::guitest::freePorts(13);
  const int tm = p[0], pub = p[1], sim = p[2], sim_cb = p[3], l3d = p[4], l3dx = p[5], l3d_cb = p[6], th = p[7],
            th_cb = p[8], dr = p[9], gb = p[10], dr_cb = p[11];
  // rcnode on its own ports: etc/rcnode.conf with them.
  QFile in(QString(root) + "/etc/rcnode.conf");
  QVERIFY(in.open(QIODevice::ReadOnly));
  QString conf = QString::fromUtf8(in.readAll());
  conf.replace("-p 9999", QString("-p %1").arg(tm)).replace("-p 9998", QString("-p %1").arg(pub));
  const QString rcnode_conf = dir_ + "/rcnode.conf";
  QFile out(rcnode_conf);
  QVERIFY(out.open(QIODevice::WriteOnly));
  out.write(conf.toUtf8());
  out.close();
  const QString topic = "IceStorm/TopicManager:" + ep(tm);
  const QString rcnode_cmd = "tools/rcnode '--Ice.Config=" + rcnode_conf + "'";
  const QString sim_cmd = simulatorCommand(sim, sim_cb);
  const QString l3d_cmd = laser3dCommand(l3d, l3dx, l3d_cb, topic, sim);
  const QString th_cmd = thermalCommand(th, th_cb, topic, sim);
  const QString dr_cmd = baseCommand(dr, gb, dr_cb, topic, sim);
  laser_conf_ = dir_ + "/laser3d.conf";  // a copy: Save from the GUI leaves etc/ alone
  QFile::remove(laser_conf_);
  QVERIFY(QFile::copy(QString(root) + "/etc/laser3d.conf", laser_conf_));
  QString xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<rcmanager>\n";
  xml += node("rcnode", topic, {}, rcnode_cmd, "", -300, 0);
  xml += node("simulator", "commonbehavior:" + ep(sim_cb), {}, sim_cmd, "etc/simulator.conf", -150, 0);
  xml += node("laser3d", "commonbehavior:" + ep(l3d_cb), {"rcnode", "simulator"}, l3d_cmd, laser_conf_, 0, -50);
  xml += node("thermalcamera", "commonbehavior:" + ep(th_cb), {"rcnode", "simulator"}, th_cmd,
              "etc/thermalcamera.conf", 0, 50);
  xml += node("differentialrobot", "commonbehavior:" + ep(dr_cb), {"rcnode", "simulator"}, dr_cmd,
              "etc/differentialrobot.conf", 0, 150);
  xml += node("ghost", "commonbehavior:" + ep(ghost_->port()), {}, "", "", 150, 0);
  xml += "</rcmanager>\n";
  file_ = dir_ + "/deploy.xml";
  QFile f(file_);
  QVERIFY(f.open(QIODevice::WriteOnly));
  f.write(xml.toUtf8());
  f.close();

  rc::gui::ManagerConfig cfg;
  cfg.deployment_file = file_;
  cfg.out_dir = out_;
  cfg.laser = "laser3dext:" + ep(l3dx);
  cfg.thermal = "thermalcamera:" + ep(th);
  cfg.odometry = "differentialrobot:" + ep(dr);
  cfg.camera = "cameraext:" + ep(ghost_->port());  // frozen: every call waits out its timeout
  cfg.fusion = "fusion:" + ep(ghost_->port());  // 8 s a call; no mapper, no novelty detector
  cfg.mapper.clear();
  cfg.novelty.clear();
  cfg.start_timeout_s = 30;
  drive_ = "differentialrobot:" + ep(dr);
  watch_ = std::make_unique<rc::guitest::StallWatch>();
  w_ = std::make_unique<rc::gui::ManagerWindow>(cfg);
  w_->show();
  QVERIFY(QTest::qWaitForWindowExposed(w_.get()));
  // Watched from here on, after the first layout and paint (fonts and plugins load once, then).
  QTest::qWait(1000);
  watch_->start();
}

void TestManagerStates::neverStarted() {
  QTRY_VERIFY_WITH_TIMEOUT(w_->probeRounds() >= 2, 10000);
  QVERIFY(noneAlive(components_ + QStringList{"ghost"}));
  QVERIFY2(w_->lastProbeError("laser3d").contains("ConnectionRefused"), qPrintable(w_->lastProbeError("laser3d")));
  QVERIFY2(w_->lastProbeError("ghost").contains("imeout"), qPrintable(w_->lastProbeError("ghost")));
  // The live views say why they have nothing: a refused connection, or no answer from the frozen peer.
  QTRY_VERIFY_WITH_TIMEOUT(w_->laserView()->why().contains("not running (connection refused)"), 10000);
  QTRY_VERIFY_WITH_TIMEOUT(w_->pathView()->why().contains("not running (connection refused)"), 10000);
  QTRY_VERIFY_WITH_TIMEOUT(w_->rgbView()->why().contains("no answer"), 10000);
  QTRY_VERIFY_WITH_TIMEOUT(w_->mapView()->why().contains("no answer"), 30000);
  QVERIFY(!w_->laserView()->connected() && !w_->rgbView()->connected() && !w_->mapView()->connected());

  int m = mark();
  w_->select("laser3d");
  QTRY_VERIFY_WITH_TIMEOUT(w_->commonBehaviorStatus().contains("not connected: not running (connection refused)"),
                           10000);
  w_->setPeriod(200);
  QVERIFY(waitMessage("! laser3d: setPeriod(200 ms) failed: not running (connection refused)", m));
  w_->applyParameters();  // nothing fetched from a component that is not running
  QVERIFY(waitMessage("! apply parameters refused: no parameters of laser3d fetched yet", m));
  w_->startLaserSweep();
  QVERIFY(waitMessage("! laser sweep refused: not running (connection refused)", m));
  w_->configEditor()->appendPlainText("# edited before any start");
  w_->saveConfig();
  QVERIFY(waitMessage("saved " + laser_conf_, m));
  w_->stop({"laser3d"});
  QVERIFY(waitMessage("laser3d: not running", m));
  QTRY_VERIFY_WITH_TIMEOUT(!w_->busy(), 20000);

  // The ghost: no config file to save; CommonBehavior waits out its timeout, not the window.
  m = mark();
  w_->select("ghost");
  w_->saveConfig();
  QVERIFY(waitMessage("! save refused: ghost has no configFile in the deployment", m));
  QTRY_VERIFY_WITH_TIMEOUT(w_->commonBehaviorStatus().contains("not connected: no answer"), 10000);
  w_->setPeriod(100);
  QVERIFY(waitMessage("! ghost: setPeriod(100 ms) failed: no answer", m, 15000));
  w_->select("no-such-component");
  QVERIFY(waitMessage("! no component 'no-such-component'", m));
  QVERIFY(ghost_->calls() > 0);
  checkGuiThread("never started");
}

void TestManagerStates::attachedIdle() {
  int m = mark();
  w_->start({"laser3d", "thermalcamera", "differentialrobot"});
  QTRY_VERIFY_WITH_TIMEOUT(w_->busy(), 5000);
  w_->start({"laser3d"});  // while the first start runs: queued, and said so
  QVERIFY(waitMessage("start laser3d: queued behind the operation in progress", m));
  QElapsedTimer t;
  t.start();
  while (!allAlive(components_) && t.elapsed() < 60000) QTest::qWait(50);
  if (!allAlive(components_)) dumpOnFailure();
  QVERIFY(allAlive(components_));
  QVERIFY(waitMessage("up: 5 of 5 up", m, 60000));
  QTRY_VERIFY_WITH_TIMEOUT(!w_->busy(), 30000);
  QVERIFY(waitMessage("laser3d: already running", m));  // the queued start found it up

  m = mark();
  w_->select("laser3d");
  QTRY_VERIFY_WITH_TIMEOUT(w_->commonBehaviorStatus().contains("laser3d: period"), 10000);
  w_->setPeriod(250);
  QVERIFY(waitMessage("laser3d: period set to 250 ms", m));
  QTRY_VERIFY_WITH_TIMEOUT(w_->commonBehaviorStatus().contains("period 250 ms"), 10000);
  w_->applyParameters();  // the editable ones of the table as fetched: accepted, or refused with a reason
  QTRY_VERIFY_WITH_TIMEOUT(since(m).contains("laser3d: ") &&
                               (since(m).contains("laser3d: parameters sent") ||
                                since(m).contains("! apply parameters: laser3d has no editable parameters") ||
                                since(m).contains("! laser3d: setParameterList failed: ")),
                           10000);
  std::printf("apply parameters, attached:\n%s\n", qPrintable(since(m)));
  w_->configEditor()->appendPlainText("# edited while attached");
  w_->saveConfig();
  QVERIFY(waitMessage("saved " + laser_conf_ + " (restart laser3d to apply)", m));
  // Live views: attached, no sweep asked for yet; thermal frames and odometry flow.
  QTRY_VERIFY_WITH_TIMEOUT(w_->laserView()->connected(), 10000);
  QTRY_VERIFY_WITH_TIMEOUT(w_->thermalView()->hasData(), 30000);
  QTRY_VERIFY_WITH_TIMEOUT(w_->pathView()->connected(), 10000);
  checkGuiThread("attached, idle");
}

void TestManagerStates::streaming() {
  int m = mark();
  w_->startLaserSweep();
  QVERIFY(waitMessage("laser: sweeping -0.60..0.60 rad at 0.60 rad/s", m));
  QTRY_VERIFY_WITH_TIMEOUT(w_->cloudView()->points() > 1000, 60000);
  {
    Ice::CommunicatorHolder ic(Ice::initialize());
    auto base = Ice::uncheckedCast<RoboCompDifferentialRobot::DifferentialRobotPrx>(
        ic->stringToProxy(drive_.toStdString())->ice_timeout(2000));
    QString error;
    QElapsedTimer t;
    t.start();
    for (;;) {  // the base may still be attaching to the simulator
      try {
        base->setSpeedBase(300, 0.6);
        break;
      } catch (const RoboCompGenericBase::HardwareFailedException& e) {
        error = QString::fromStdString(e.what);
      } catch (const Ice::Exception& e) {
        error = e.what();
      }
      QVERIFY2(t.elapsed() < 15000, qPrintable("setSpeedBase: " + error));
      QTest::qWait(200);
    }
    QTRY_VERIFY_WITH_TIMEOUT(w_->pathView()->poses() >= 5, 30000);
  }
  // Restart one component while everything streams: it comes back and its view gets new frames.
  m = mark();
  w_->restart({"thermalcamera"});
  QVERIFY(waitMessage("thermalcamera: started, pid", m, 30000));
  QVERIFY(waitMessage("up: 3 of 3 up", m, 60000));  // thermalcamera and what it depends on
  const int frames = w_->thermalView()->updates();
  QTRY_VERIFY_WITH_TIMEOUT(w_->thermalView()->updates() > frames + 2, 30000);
  QTRY_VERIFY_WITH_TIMEOUT(!w_->busy(), 30000);
  // Changing the period of a streaming component.
  w_->select("thermalcamera");
  w_->setPeriod(120);
  QVERIFY(waitMessage("thermalcamera: period set to 120 ms", m));
  QVERIFY(allAlive(components_));
  checkGuiThread("streaming");
}

void TestManagerStates::hardwareGone() {
  killGroup("simulator");
  QTRY_VERIFY_WITH_TIMEOUT(!w_->isAlive("simulator"), 10000);
  // The components lose their hardware: the views and the actions say so, nothing crashes.
  QTRY_VERIFY_WITH_TIMEOUT(w_->pathView()->why().contains("hardware failed: "), 20000);
  std::printf("odometry view, simulator gone: %s\n", qPrintable(w_->pathView()->why()));
  int m = mark();
  w_->startLaserSweep();
  QTRY_VERIFY_WITH_TIMEOUT(since(m).contains("laser sweep refused: ") || since(m).contains("laser: sweeping"), 10000);
  std::printf("sweep with the simulator gone: %s\n", qPrintable(since(m).trimmed()));
  QVERIFY2(since(m).contains("! laser sweep refused: hardware failed: "), qPrintable(since(m)));
  w_->select("laser3d");
  QTRY_VERIFY_WITH_TIMEOUT(w_->commonBehaviorStatus().contains("laser3d: period"), 10000);
  w_->setPeriod(300);
  QVERIFY(waitMessage("laser3d: period set to 300 ms", m));
  QTest::qWait(1500);  // a few poll rounds against the missing hardware
  QVERIFY(allAlive({"rcnode", "laser3d", "thermalcamera", "differentialrobot"}));

  // The simulator back from the GUI: the components attach again and data flows.
  m = mark();
  w_->start({"simulator"});
  QVERIFY(waitMessage("simulator: started, pid", m, 20000));
  QTRY_VERIFY_WITH_TIMEOUT(w_->isAlive("simulator"), 30000);
  QTRY_VERIFY_WITH_TIMEOUT(!w_->busy(), 30000);
  QTRY_VERIFY_WITH_TIMEOUT(w_->pathView()->connected() && w_->pathView()->why().isEmpty(), 30000);
  const int frames = w_->thermalView()->updates();
  QTRY_VERIFY_WITH_TIMEOUT(w_->thermalView()->updates() > frames + 2, 30000);
  QElapsedTimer t;
  t.start();
  bool sweeping = false;
  while (!sweeping && t.elapsed() < 30000) {  // laser3d re-attaches on its own schedule
    const int mm = mark();
    w_->startLaserSweep();
    QTRY_VERIFY_WITH_TIMEOUT(since(mm).contains("laser sweep refused: ") || since(mm).contains("laser: sweeping"),
                             10000);
    sweeping = since(mm).contains("laser: sweeping");
    if (!sweeping) QTest::qWait(500);
  }
  QVERIFY2(sweeping, qPrintable(since(m)));
  const int clouds = w_->cloudView()->updates();
  QTRY_VERIFY_WITH_TIMEOUT(w_->cloudView()->updates() > clouds, 60000);
  checkGuiThread("hardware gone and back");
}

void TestManagerStates::rcnodeDown() {
  killGroup("rcnode");
  QTRY_VERIFY_WITH_TIMEOUT(!w_->isAlive("rcnode"), 10000);
  // Without IceStorm the components keep serving their own interfaces; the views keep polling.
  int m = mark();
  const int frames = w_->thermalView()->updates();
  QTRY_VERIFY_WITH_TIMEOUT(w_->thermalView()->updates() > frames + 2, 30000);
  w_->select("differentialrobot");
  QTRY_VERIFY_WITH_TIMEOUT(w_->commonBehaviorStatus().contains("differentialrobot: period"), 10000);
  w_->setPeriod(150);
  QVERIFY(waitMessage("differentialrobot: period set to 150 ms", m));
  w_->startLaserSweep();
  QVERIFY(waitMessage("laser: sweeping", m));
  QTest::qWait(1000);
  QVERIFY(allAlive({"simulator", "laser3d", "thermalcamera", "differentialrobot"}));
  w_->start({"rcnode"});
  QVERIFY(waitMessage("rcnode: started, pid", m, 20000));
  QTRY_VERIFY_WITH_TIMEOUT(w_->isAlive("rcnode"), 30000);
  QTRY_VERIFY_WITH_TIMEOUT(!w_->busy(), 30000);
  checkGuiThread("rcnode down and back");
}

void TestManagerStates::whileStopping() {
  int m = mark();
  w_->stop();
  QTRY_VERIFY_WITH_TIMEOUT(w_->busy(), 5000);
  // Actions while the components go down: each answered, none waits on the GUI thread.
  w_->select("laser3d");
  w_->setPeriod(220);
  w_->startLaserSweep();
  w_->applyParameters();
  w_->configEditor()->appendPlainText("# edited while stopping");
  w_->saveConfig();
  w_->restart({"thermalcamera"});
  QVERIFY(waitMessage("restart thermalcamera: queued behind the operation in progress", m));
  QVERIFY(waitMessage("saved " + laser_conf_, m));
  QTRY_VERIFY_WITH_TIMEOUT(since(m).contains("laser3d: setPeriod(220 ms) failed: ") ||
                               since(m).contains("laser3d: period set to 220 ms"),
                           15000);
  QTRY_VERIFY_WITH_TIMEOUT(since(m).contains("laser sweep refused: ") || since(m).contains("laser: sweeping"), 15000);
  QTRY_VERIFY_WITH_TIMEOUT(since(m).contains("apply parameters") || since(m).contains("laser3d: setParameterList") ||
                               since(m).contains("laser3d: parameters sent"),
                           15000);
  // The queued restart runs after the stop: thermalcamera (and what it needs) up again, the rest down.
  QVERIFY(waitMessage("up: 3 of 3 up", m, 60000));
  QTRY_VERIFY_WITH_TIMEOUT(!w_->busy(), 30000);
  QTRY_VERIFY_WITH_TIMEOUT(allAlive({"rcnode", "simulator", "thermalcamera"}), 20000);
  QTRY_VERIFY_WITH_TIMEOUT(noneAlive({"laser3d", "differentialrobot"}), 20000);
  std::printf("while stopping:\n%s\n", qPrintable(since(m)));
  checkGuiThread("while stopping");
}

void TestManagerStates::closingWhileStartWaits() {
  // The ghost has no upCommand: Start waits for it to answer (start_timeout_s = 30 s). Closing the
  // window then must not wait that out, nor the frozen calls of the views (up to 8 s each).
  int m = mark();
  w_->start({"ghost"});
  QVERIFY(waitMessage("ghost: has no upCommand; waiting for it to answer", m));
  QTest::qWait(300);
  checkGuiThread("before closing");
  watch_->stop();
  QElapsedTimer t;
  t.start();
  w_.reset();
  const qint64 ms = t.elapsed();
  std::printf("window closed in %lld ms while a start waited (it would wait up to 30 s)\n", (long long)ms);
  // The interrupted start returns within its 0.1 s poll, each pending call at once: 10 s is a
  // generous bound that a close waiting for the start (30 s) or a map call (8 s + 8 s) would miss.
  QVERIFY2(ms < 10000, qPrintable(QString("closing took %1 ms").arg(ms)));
  QCOMPARE(rc::gui::remoteCallsOnGuiThread() - gui_calls0_, 0);
}

void TestManagerStates::cleanupTestCase() {
  w_.reset();
  // Whatever a test left running goes, as rc-deploy down would do it (the runner script also does).
  try {
    rc::deploy::Options o;
    o.out_dir = out_.toStdString();
    rc::deploy::Controller c(
        rc::deploy::Deployment::load(file_.toStdString()), o, [](const std::string&) {},
        [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); });
    c.down();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cleanup: %s\n", e.what());
  }
  watch_.reset();
  ghost_.reset();
}

int main(int argc, char** argv) {
  if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY") && !std::getenv("QT_QPA_PLATFORM")) {
    std::printf("SKIP: no display; run through tests/gui/run_under_xvfb.sh (needs Xvfb)\n");
    return 77;
  }
  QApplication app(argc, argv);
  TestManagerStates t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_manager_states.moc"

// The manager GUI under Xvfb (tests/gui/run_under_xvfb.sh): a deployment of real processes on
// free ports (simulator without the RGB camera, laser3d, thermalcamera) plus a "ghost" whose
// endpoint accepts TCP but never speaks Ice, so every probe of it times out. The window must stay
// responsive, turn nodes green after Start and red after Stop, and show the live views.
#include <DifferentialRobot.h>
#include <RcFusion.h>
#include <Ice/Ice.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <QApplication>
#include <QComboBox>
#include <QDir>
#include <QElapsedTimer>
#include <QFile>
#include <QPlainTextEdit>
#include <QTimer>
#include <QtTest>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>
#include <rc/deploy/controller.hpp>

#include "gui_test_support.hpp"
#include "manager_window.hpp"
#include "workers.hpp"

using rc::guitest::baseCommand;
using rc::guitest::ep;
using rc::guitest::node;
using rc::guitest::laser3dCommand;
using rc::guitest::simulatorCommand;
using rc::guitest::thermalCommand;
using rc::guitest::freePorts;

namespace {

// Listens and never accepts: the kernel completes the handshake, Ice waits for a validation
// message that never comes, and the call times out.
int hangingListener(int* port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::listen(fd, 1);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  *port = ntohs(a.sin_port);
  return fd;
}



}  // namespace

class TestManagerGui : public QObject {
  Q_OBJECT

 private slots:
  void initTestCase();
  void deadEndpointKeepsEventLoopResponsive();
  void startFromGuiTurnsNodesGreenAndShowsViews();
  void stopFromGuiTurnsNodesRed();
  void fusedMapColourModesAndMarkers();
  void victimListShowsFusionVictims();
  void cleanupTestCase();

 private:
  void shot(QWidget* w, const QString& name);
  QString dir_;
  QString file_, out_, shots_;
  int hang_fd_ = -1;
  std::unique_ptr<rc::gui::ManagerWindow> w_;
  QString drive_;
  const QStringList started_{"simulator", "laser3d", "thermalcamera", "differentialrobot"};
};

void TestManagerGui::initTestCase() {
  dir_ = rc::guitest::testDir();
  QVERIFY2(!dir_.isEmpty(), "no test folder (RC_GUI_TEST_DIR unset and no temporary folder)");
  const char* root = std::getenv("RC_ROOT");
  QVERIFY2(root && std::getenv("RC_BUILD_DIR"), "RC_ROOT and RC_BUILD_DIR must be set (CTest sets them)");
  shots_ = QString(root) + "/out/screenshots";
  QDir().mkpath(shots_);
  out_ = dir_ + "/out";

  // The hanging listener first: it stays open, so none of the free ports can be its port.
  int hang = 0;
  hang_fd_ = hangingListener(&hang);
  const std::vector<int> p = freePorts(11);
  const int sim = p[0], sim_cb = p[1], l3d = p[2], l3dx = p[3], l3d_cb = p[4], th = p[5], th_cb = p[6], tm = p[7],
            dr = p[8], gb = p[9], dr_cb = p[10];
  const QString topic = "IceStorm/TopicManager:" + ep(tm);  // no rcnode: components start without it
  const QString sim_cmd = simulatorCommand(sim, sim_cb);
  const QString l3d_cmd = laser3dCommand(l3d, l3dx, l3d_cb, topic, sim);
  const QString th_cmd = thermalCommand(th, th_cb, topic, sim);
  const QString dr_cmd = baseCommand(dr, gb, dr_cb, topic, sim);
  // laser3d's config as the manager shows it: a copy, so that saving from the GUI leaves etc/ alone.
  const QString laser_conf = dir_ + "/laser3d.conf";
  QFile::remove(laser_conf);
  QVERIFY(QFile::copy(QString(root) + "/etc/laser3d.conf", laser_conf));
  QString xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<rcmanager>\n";
  xml += node("simulator", "commonbehavior:" + ep(sim_cb), {}, sim_cmd, "etc/simulator.conf", -150, 0);
  xml += node("laser3d", "commonbehavior:" + ep(l3d_cb), {"simulator"}, l3d_cmd, laser_conf, 0, -50);
  xml += node("thermalcamera", "commonbehavior:" + ep(th_cb), {"simulator"}, th_cmd, "etc/thermalcamera.conf", 0, 50);
  xml += node("differentialrobot", "commonbehavior:" + ep(dr_cb), {"simulator"}, dr_cmd, "etc/differentialrobot.conf",
              0, 150);
  xml += node("ghost", "commonbehavior:" + ep(hang), {"laser3d"}, "", "", 150, 0);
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
  cfg.camera = "cameraext:" + ep(hang);  // times out: must show "not connected"
  cfg.odometry = "differentialrobot:" + ep(dr);
  // The desktop side hangs too: the map dock must say so without freezing anything.
  cfg.fusion = "fusion:" + ep(hang);
  cfg.mapper = "mapper:" + ep(hang);
  cfg.novelty = "novelty:" + ep(hang);
  drive_ = "differentialrobot:" + ep(dr);
  cfg.probe_timeout_ms = 300;
  w_ = std::make_unique<rc::gui::ManagerWindow>(cfg);
  w_->show();
  QVERIFY(QTest::qWaitForWindowExposed(w_.get()));
}

void TestManagerGui::shot(QWidget* w, const QString& name) {
  const QString path = shots_ + "/" + name + ".png";
  QVERIFY2(w->grab().save(path), qPrintable("cannot write " + path));
  std::printf("screenshot: %s\n", qPrintable(path));
}

void TestManagerGui::deadEndpointKeepsEventLoopResponsive() {
  // The GUI thread's event loop watched for 3 s while every probe round waits out the ghost. No
  // remote call may run on it (counted exactly), and it may not stall beyond kStallBoundMs
  // (gui_test_support.hpp: why that bound holds on a loaded machine and still catches a blocked call).
  const int calls0 = rc::gui::remoteCallsOnGuiThread();
  rc::guitest::StallWatch watch;
  QElapsedTimer clock;
  clock.start();
  const int rounds0 = w_->probeRounds();
  watch.start();
  while (clock.elapsed() < 3000) QTest::qWait(5);
  watch.stop();
  std::printf("GUI thread: longest stall %lld ms in 3 s (control thread %lld ms); %d probe rounds\n",
              (long long)watch.worst(), (long long)watch.controlWorst(), w_->probeRounds() - rounds0);
  QVERIFY2(rc::gui::remoteCallsOnGuiThread() == calls0,
           qPrintable("a remote call ran on the GUI thread: " + rc::gui::lastRemoteCallOnGuiThread()));
  QVERIFY2(watch.worst() < rc::guitest::kStallBoundMs,
           qPrintable(QString("the event loop stalled for %1 ms (control thread %2 ms)")
                          .arg(watch.worst())
                          .arg(watch.controlWorst())));
  QVERIFY(w_->probeRounds() - rounds0 >= 3);
  QVERIFY(!w_->isAlive("ghost"));
  QVERIFY2(w_->lastProbeError("ghost").contains("imeout", Qt::CaseInsensitive),
           qPrintable("ghost: " + w_->lastProbeError("ghost")));
  for (const auto& a : started_) QVERIFY(!w_->isAlive(a));
  QTRY_VERIFY_WITH_TIMEOUT(!w_->rgbView()->connected(), 5000);
  QTRY_VERIFY_WITH_TIMEOUT(!w_->pathView()->connected(), 5000);
  shot(w_->graph(), "graph-stopped-before");
}

void TestManagerGui::startFromGuiTurnsNodesGreenAndShowsViews() {
  w_->start({"laser3d", "thermalcamera", "differentialrobot"});
  const auto all_alive = [&] {
    return std::all_of(started_.begin(), started_.end(), [&](const QString& a) { return w_->isAlive(a); });
  };
  QElapsedTimer up_clock;
  up_clock.start();
  while (!all_alive() && up_clock.elapsed() < 60000) QTest::qWait(50);
  if (!all_alive()) {
    // Say why: the controller's messages (they carry the log tail of a component that failed) and each log.
    std::printf("components not up after %lld ms; controller messages:\n%s\n", (long long)up_clock.elapsed(),
                qPrintable(w_->messages()));
    for (const auto& a : started_) {
      QFile log(out_ + "/logs/" + a + ".log");
      std::printf("%s alive=%d probe error '%s'; log %s:\n%s\n", qPrintable(a), int(w_->isAlive(a)),
                  qPrintable(w_->lastProbeError(a)), qPrintable(log.fileName()),
                  log.open(QIODevice::ReadOnly) ? log.readAll().right(3000).constData() : "(missing)");
    }
  }
  QVERIFY(all_alive());
  std::printf("components up after %lld ms\n", (long long)up_clock.elapsed());
  QVERIFY(!w_->isAlive("ghost"));

  // CommonBehavior of the selected component.
  w_->select("laser3d");
  QTRY_VERIFY_WITH_TIMEOUT(w_->commonBehaviorStatus().contains("period"), 10000);
  QVERIFY(w_->configEditor()->toPlainText().contains("Laser3DExt.Endpoints"));
  w_->configEditor()->appendPlainText("# edited in rc-manager");
  w_->saveConfig();
  QFile saved(dir_ + "/laser3d.conf");
  QVERIFY(saved.open(QIODevice::ReadOnly));
  QVERIFY(saved.readAll().contains("# edited in rc-manager\n"));
  w_->setPeriod(250);
  QTRY_VERIFY_WITH_TIMEOUT(w_->commonBehaviorStatus().contains("period 250 ms"), 10000);
  std::printf("%s\n", qPrintable(w_->commonBehaviorStatus()));

  w_->startLaserSweep();
  QTRY_VERIFY_WITH_TIMEOUT(w_->cloudView()->points() > 1000, 60000);
  QVERIFY(w_->laserView()->hasData());
  QTRY_VERIFY_WITH_TIMEOUT(w_->thermalView()->hasData(), 60000);

  // Drive the base in a circle (RoboComp units: mm/s, rad/s): the path view draws it.
  {
    Ice::CommunicatorHolder ic(Ice::initialize());
    auto base = Ice::uncheckedCast<RoboCompDifferentialRobot::DifferentialRobotPrx>(
        ic->stringToProxy(drive_.toStdString())->ice_timeout(2000));
    // The base may still be attaching to the simulator: retry for a while.
    QString error;
    QElapsedTimer t;
    t.start();
    for (;;) {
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
    try {
      base->setSpeedBase(0, 0);
    } catch (const std::exception&) {
    }
  }
  QTest::qWait(600);  // the log tail (1 s timer) and a repaint
  shot(w_->graph(), "graph");
  shot(w_->laserView(), "laser");
  shot(w_->thermalView(), "thermal");
  shot(w_->cloudView(), "map3d");
  shot(w_->pathView(), "odometry");
  shot(w_.get(), "window");
}

void TestManagerGui::stopFromGuiTurnsNodesRed() {
  w_->stop();
  QTRY_VERIFY_WITH_TIMEOUT(
      std::none_of(started_.begin(), started_.end(), [&](const QString& a) { return w_->isAlive(a); }), 60000);
  QTRY_VERIFY_WITH_TIMEOUT(!w_->busy(), 30000);
  shot(w_->graph(), "graph-stopped");
}

void TestManagerGui::fusedMapColourModesAndMarkers() {
  QTRY_VERIFY_WITH_TIMEOUT(!w_->mapView()->connected(), 10000);
  // A 4 m x 3 m floor at z = 0 with a warm 1 m x 0.5 m body lying on it (36 °C against 20 °C),
  // red floor, green body; the view gets it the way MapWorker hands it over.
  QVector<QVector3D> xyz;
  QVector<QRgb> rgb;
  QVector<float> t;
  for (int i = 0; i < 80; ++i)
    for (int j = 0; j < 60; ++j) {
      const float x = i * 0.05f, y = j * 0.05f;
      const bool body = x >= 1.5f && x < 2.5f && y >= 1.25f && y < 1.75f;
      xyz.push_back(QVector3D(x, y, body ? 0.25f : 0.0f));
      rgb.push_back(body ? qRgb(0, 200, 0) : qRgb(200, 0, 0));
      t.push_back(j == 0 ? NAN : body ? 36.0f : 20.0f);
    }
  auto* v = w_->mapView();
  v->setConnection(true, {});
  v->setMap(xyz, rgb, t, 30.0f);
  QCOMPARE(v->points(), xyz.size());
  const int floor = 10 * 60 + 10, body = 40 * 60 + 30, unseen = 10 * 60;
  v->setMode(rc::gui::MapView::Mode::Rgb);
  QCOMPARE(v->colourOf(floor), qRgb(200, 0, 0));
  QCOMPARE(v->colourOf(body), qRgb(0, 200, 0));
  v->setMode(rc::gui::MapView::Mode::Binarised);
  QCOMPARE(v->colourOf(body), qRgb(255, 40, 30));
  QCOMPARE(v->colourOf(floor), qRgb(40, 90, 255));
  QCOMPARE(v->colourOf(unseen), qRgb(90, 90, 90));
  v->setMode(rc::gui::MapView::Mode::Temperature);
  // The range is 20..36 °C: the body is the hottest colour of the map, the floor the coldest.
  QCOMPARE(v->colourOf(body), rc::gui::ThermalView::colour(1.0));
  QCOMPARE(v->colourOf(floor), rc::gui::ThermalView::colour(0.0));
  v->setMode(rc::gui::MapView::Mode::Height);
  QVERIFY(v->colourOf(body) != v->colourOf(floor));
  v->setMarkers({{QVector3D(2.0f, 1.5f, 0.25f), QVector3D(1.0f, 0.5f, 0.3f), "victim 1  36.0 C",
                  rc::gui::MapMarker::Kind::Victim}});
  v->setPath({QVector3D(0, 0, 0), QVector3D(1, 0.5f, 0), QVector3D(2, 1, 0)});
  QCOMPARE(v->markers(), 1);
  // The mode selector in the dock drives the view.
  auto* mode = w_->findChild<QComboBox*>("mapMode");
  QVERIFY(mode);
  mode->setCurrentIndex(3);
  QCOMPARE(v->mode(), rc::gui::MapView::Mode::Binarised);
  v->parentWidget()->parentWidget()->raise();
  v->resize(500, 400);
  const QImage img = v->grab().toImage();
  int magenta = 0, hot = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const QRgb c = img.pixel(x, y);
      if (c == qRgb(255, 0, 255)) ++magenta;
      if (c == qRgb(255, 40, 30)) ++hot;
    }
  std::printf("map view: %d victim-box pixels, %d hot pixels\n", magenta, hot);
  QVERIFY(magenta > 50);
  QVERIFY(hot > 50);
  shot(v, "fused-map-binarised");
}

// The map dock's list shows rc::Victim as fusion serves it (getVictimsPlaced or getVictims;
// docs/victims.md's fields): two victims given out of id order come out one row each, in id order,
// with every field as sent. Where they come from: test_manager_victims.cpp.
void TestManagerGui::victimListShowsFusionVictims() {
  auto* list = w_->victimList();
  QVERIFY(list);
  QCOMPARE(w_->findChild<rc::gui::VictimList*>("victimList"), list);
  rc::Victim a;
  a.id = 7;
  a.x = 2.5;
  a.y = -1.25;
  a.z = 0.11;
  a.lengthM = 1.42;
  a.widthM = 0.47;
  a.heightM = 0.21;
  a.posture = "lying";
  a.peakC = 34.6f;
  a.meanC = 31.2f;
  a.confidence = 0.83f;
  a.points = 412;
  a.seenStampsUs = {1000000, 6000000, 11000000};
  rc::Victim b = a;
  b.id = 3;
  b.x = -4.0;
  b.posture = "sitting";
  b.confidence = 0.4f;
  b.seenStampsUs = {21000000};
  const rc::gui::VictimRow ra = rc::gui::victimRow(a);
  QCOMPARE(ra.id, 7);
  QCOMPARE(ra.posture, QString("lying"));
  QCOMPARE(ra.sweeps, 3);
  list->setVictims({ra, rc::gui::victimRow(b)});
  QCOMPARE(list->rows(), 2);
  const QStringList cols = rc::gui::VictimList::columns();
  auto col = [&](const char* name) { return int(cols.indexOf(name)); };
  QCOMPARE(list->text(0, col("id")), QString("3"));
  QCOMPARE(list->text(0, col("posture")), QString("sitting"));
  QCOMPARE(list->text(0, col("x (m)")), QString("-4.00"));
  QCOMPARE(list->text(0, col("sweeps")), QString("1"));
  QCOMPARE(list->text(1, col("id")), QString("7"));
  QCOMPARE(list->text(1, col("x (m)")), QString("2.50"));
  QCOMPARE(list->text(1, col("y (m)")), QString("-1.25"));
  QCOMPARE(list->text(1, col("extent (m)")), QString("1.42 x 0.47 x 0.21"));
  QCOMPARE(list->text(1, col("peak °C")), QString("34.6"));
  QCOMPARE(list->text(1, col("mean °C")), QString("31.2"));
  QCOMPARE(list->text(1, col("confidence")), QString("0.83"));
  QCOMPARE(list->text(1, col("points")), QString("412"));
  list->setVictims({});
  QCOMPARE(list->rows(), 0);
}

void TestManagerGui::cleanupTestCase() {
  w_.reset();  // waits for its threads (a pending stop included)
  // Whatever a failed test left running goes, as rc-deploy down would do it.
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
  if (hang_fd_ >= 0) ::close(hang_fd_);
}

int main(int argc, char** argv) {
  if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY") && !std::getenv("QT_QPA_PLATFORM")) {
    std::printf("SKIP: no display; run through tests/gui/run_under_xvfb.sh (needs Xvfb)\n");
    return 77;
  }
  QApplication app(argc, argv);
  TestManagerGui t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_manager_gui.moc"

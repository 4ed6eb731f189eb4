// The manager's victims list under Xvfb (tests/gui/run_under_xvfb.sh), over Ice against a real
// fusion: rcnode, the simulator (a child lying on its side in front of the robot, the scene of
// tests/integration/test_fusion.py), laser3d on the rotating rig, camera, thermalcamera,
// differentialrobot and fusion on free ports, one sweep fused. The mapper is this test's own
// servant of rc::Mapper, so that its correction is a known one: its sweep poses put the sweep
// C = (yaw 0.1 rad, shift 0.7, -0.4, 0.05 m) away from the odometry, its map is the fused sweep
// moved by C. The list must show fusion's getVictimsPlaced over those poses (map frame: the victim
// moved by C), keep the last good list and show the error when getVictimsPlaced refuses the poses,
// and fall back to getVictims labelled "odometry frame (mapper unavailable)" when the mapper has no
// poses and when it is gone.
#include <Ice/Ice.h>
#include <RcFusion.h>
#include <RcLaser.h>
#include <RcMapper.h>

#include <QApplication>
#include <QComboBox>
#include <QDir>
#include <QDockWidget>
#include <QFile>
#include <QtTest>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <rc/deploy/controller.hpp>
#include <vector>

#include "gui_test_support.hpp"
#include "manager_window.hpp"
#include "workers.hpp"

using rc::guitest::baseCommand;
using rc::guitest::ep;
using rc::guitest::laser3dCommand;
using rc::guitest::node;
using rc::guitest::thermalCommand;

namespace {

// tests/integration/test_fusion.py's room: a hot front wall, a child (1.1 x 0.3 x 0.4 m, 33 degC)
// lying on the floor at (1.9, 0, 0.2) in front of the robot at the origin.
const char* kScene = R"(scene gui-victims-test
version 1
environment ambient 20
material floor    rgb 0.45 0.45 0.45 temperature 20 emissivity 0.95 reflectivity 0.40
material hotwall  rgb 0.80 0.08 0.08 temperature 20 emissivity 0.99 reflectivity 0.60 temperature_field gradient temperature2 60 gradient_origin 0 0 0 gradient_axis 0 0 1 gradient_length 2
material wall     rgb 0.70 0.70 0.70 temperature 20 emissivity 0.92 reflectivity 0.60
material skin     rgb 0.75 0.55 0.45 temperature 33 emissivity 0.98 reflectivity 0.05
plane name floor point 0 0 0 normal 0 0 1 material floor
box name front centre 2.5 0 1.5 size 0.2 8 3 material hotwall
box name back  centre -3.5 0 1.5 size 0.2 8 3 material wall
box name left  centre -0.5 3.5 1.5 size 8 0.2 3 material wall
box name right centre -0.5 -3.5 1.5 size 8 0.2 3 material wall
box name child centre 1.9 0 0.2 size 0.3 1.1 0.4 material skin
)";

// The known correction map <- odometry.
const double kYaw = 0.1, kTx = 0.7, kTy = -0.4, kTz = 0.05;

struct M34 {
  double m[3][4];
};
M34 fromPose(const rc::Pose& p) {
  return {{{p.m00, p.m01, p.m02, p.tx}, {p.m10, p.m11, p.m12, p.ty}, {p.m20, p.m21, p.m22, p.tz}}};
}
rc::Pose toPose(const M34& a) {
  return {a.m[0][0], a.m[0][1], a.m[0][2], a.m[0][3], a.m[1][0], a.m[1][1],
          a.m[1][2], a.m[1][3], a.m[2][0], a.m[2][1], a.m[2][2], a.m[2][3]};
}
M34 mul(const M34& a, const M34& b) {
  M34 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) {
      r.m[i][j] = j == 3 ? a.m[i][3] : 0.0;
      for (int k = 0; k < 3; ++k) r.m[i][j] += a.m[i][k] * b.m[k][j];
    }
  return r;
}
M34 correction() {
  const double c = std::cos(kYaw), s = std::sin(kYaw);
  return {{{c, -s, 0, kTx}, {s, c, 0, kTy}, {0, 0, 1, kTz}}};
}
void apply(const M34& a, double x, double y, double z, double out[3]) {
  for (int i = 0; i < 3; ++i) out[i] = a.m[i][0] * x + a.m[i][1] * y + a.m[i][2] * z + a.m[i][3];
}

// The mapper of this test: one sweep mapped, placed by the known correction (Shift), or no poses
// yet (Empty), or a pose that is not rigid (NotRigid: fusion's getVictimsPlaced refuses it).
class FakeMapper : public rc::Mapper {
 public:
  enum class Mode { Shift, Empty, NotRigid };
  explicit FakeMapper(const rc::FusedSweep& sweep) : sweep_(sweep) {
    const M34 C = correction();
    const size_t n = std::min<size_t>(size_t(sweep.points), sweep.xyzWorld.size() / 3);
    map_.points = int(n);
    map_.voxelM = 0.0f;
    map_.revision = 1;
    map_.xyz.resize(3 * n);
    for (size_t i = 0; i < n; ++i) {
      double q[3];
      apply(C, sweep.xyzWorld[3 * i], sweep.xyzWorld[3 * i + 1], sweep.xyzWorld[3 * i + 2], q);
      for (int k = 0; k < 3; ++k) map_.xyz[3 * i + size_t(k)] = float(q[k]);
    }
    map_.rgb = sweep.rgb;
    map_.temperatureC = sweep.temperatureC;
  }
  void setMode(Mode m) { mode_ = m; }
  rc::SweepPoseSeq posesNow() const {
    const Mode m = mode_;
    if (m == Mode::Empty) return {};
    const M34 odo = fromPose(sweep_.worldFromRobotStart);
    M34 mapped = mul(correction(), odo);
    if (m == Mode::NotRigid)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) mapped.m[i][j] *= 1.1;
    return {rc::SweepPose{sweep_.sweepId, sweep_.startUs, true, sweep_.worldFromRobotStart, toPose(mapped)}};
  }
  rc::MapperStatus getStatus(const Ice::Current&) override {
    rc::MapperStatus s;
    s.sweepsReceived = s.sweepsMapped = s.keyframes = 1;
    s.loopClosures = s.sweepsDropped = s.sweepsQueued = 0;
    s.mapPoints = map_.points;
    s.revision = map_.revision;
    s.mode = "test";
    return s;
  }
  GetMapMarshaledResult getMap(const Ice::Current& c) override { return GetMapMarshaledResult(map_, c); }
  rc::KeyframePoseSeq getPoses(const Ice::Current&) override {
    const auto p = posesNow();
    if (p.empty()) return {};
    return {rc::KeyframePose{p[0].sweepId, p[0].stampUs, p[0].worldFromRobotOdometry, p[0].worldFromRobot}};
  }
  rc::SweepPoseSeq getSweepPoses(const Ice::Current&) override {
    ++sweep_pose_calls_;
    return posesNow();
  }
  rc::RegistrationReport getLastReport(const Ice::Current&) override { throw rc::NotAvailable("test mapper: no registration"); }
  void save(std::string, const Ice::Current&) override { throw rc::NotAvailable("test mapper: saves nothing"); }
  void reset(const Ice::Current&) override {}
  int sweepPoseCalls() const { return sweep_pose_calls_; }

 private:
  const rc::FusedSweep sweep_;
  rc::MapCloud map_;
  std::atomic<Mode> mode_{Mode::Shift};
  std::atomic<int> sweep_pose_calls_{0};
};

QString fixed2(double x) { return QString::number(x, 'f', 2); }

}  // namespace

class TestManagerVictims : public QObject {
  Q_OBJECT

 private slots:
  void initTestCase();
  void listShowsVictimsPlacedInTheMapFrame();
  void refusedPlacementKeepsTheLastGoodList();
  void withoutSweepPosesTheListIsTheOdometryFrame();
  void mapperGoneTheListIsTheOdometryFrame();
  void cleanupTestCase();

 private:
  void shot(const QString& name);
  int col(const char* name) const { return int(rc::gui::VictimList::columns().indexOf(name)); }
  QString dir_, file_, out_, shots_;
  Ice::CommunicatorPtr ic_;  // the test's own client (not the manager's: its calls are not counted)
  std::shared_ptr<rc::FusionPrx> fusion_;
  rc::FusedSweep sweep_;
  rc::Victim live_;
  Ice::ObjectAdapterPtr mapper_adapter_;
  std::shared_ptr<FakeMapper> mapper_;
  std::unique_ptr<rc::gui::ManagerWindow> w_;
};

void TestManagerVictims::initTestCase() {
  dir_ = rc::guitest::testDir();
  QVERIFY2(!dir_.isEmpty(), "no test folder (RC_GUI_TEST_DIR unset and no temporary folder)");
  const char* root = std::getenv("RC_ROOT");
  QVERIFY2(root && std::getenv("RC_BUILD_DIR"), "RC_ROOT and RC_BUILD_DIR must be set (CTest sets them)");
  shots_ = qEnvironmentVariable("RC_GUI_SHOTS", QString(root) + "/out/screenshots");
  QDir().mkpath(shots_);
  out_ = dir_ + "/out";
  const QString scene = dir_ + "/gui-victims-test.scene";
  {
    QFile f(scene);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write(kScene);
  }
  const std::vector<int> p = rc::guitest::freePorts(17);
  const int tm = p[0], pub = p[1], sim = p[2], sim_cb = p[3], l3d = p[4], l3dx = p[5], l3d_cb = p[6], cs = p[7],
            cx = p[8], c_cb = p[9], th = p[10], th_cb = p[11], dr = p[12], gb = p[13], dr_cb = p[14], fu = p[15],
            fu_cb = p[16];
  QFile in(QString(root) + "/etc/rcnode.conf");
  QVERIFY(in.open(QIODevice::ReadOnly));
  QString conf = QString::fromUtf8(in.readAll());
  conf.replace("-p 9999", QString("-p %1").arg(tm)).replace("-p 9998", QString("-p %1").arg(pub));
  const QString rcnode_conf = dir_ + "/rcnode.conf";
  {
    QFile out(rcnode_conf);
    QVERIFY(out.open(QIODevice::WriteOnly));
    out.write(conf.toUtf8());
  }
  const QString topic = "IceStorm/TopicManager:" + ep(tm);
  const QString rig = " --Include=rigs/rotating.conf";
  const QString sim_cmd =
      QString("$RC_BUILD_DIR/bin/simulator etc/simulator.conf '--Simulator.Endpoints=%1' '--CommonBehavior.Endpoints=%2'")
          .arg(ep(sim), ep(sim_cb)) +
      rig + " --Simulator.Robot=kenaf '--Simulator.Scene=" + scene + "' --Simulator.OdometryNoise=false";
  const QString cam_cmd = QString(
                              "$RC_BUILD_DIR/bin/camera etc/camera.conf '--CameraSimple.Endpoints=%1' "
                              "'--CameraExt.Endpoints=%2' '--CommonBehavior.Endpoints=%3' '--TopicManager.Proxy=%4' "
                              "'--SimCameraProxy=simcamera:%5'")
                              .arg(ep(cs), ep(cx), ep(c_cb), topic, ep(sim)) +
                          rig;
  const QString fusion_cmd = QString(
                                 "$RC_BUILD_DIR/bin/fusion etc/fusion.conf '--Fusion.Endpoints=%1' "
                                 "'--Subscriptions.Endpoints=tcp -h 127.0.0.1' '--CommonBehavior.Endpoints=%2' "
                                 "'--TopicManager.Proxy=%3' '--Laser3DExtProxy=laser3dext:%4' '--Fusion.OutputDir=%5' "
                                 "'--Fusion.Victims.MinSightings=1'")  // one sweep fused: its victim reported
                                 .arg(ep(fu), ep(fu_cb), topic, ep(l3dx), dir_ + "/fusion") +
                             rig;
  QString xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<rcmanager>\n";
  xml += node("rcnode", topic, {}, "tools/rcnode '--Ice.Config=" + rcnode_conf + "'", "", -300, 0);
  xml += node("simulator", "commonbehavior:" + ep(sim_cb), {}, sim_cmd, "etc/simulator.conf", -150, 0);
  xml += node("laser3d", "commonbehavior:" + ep(l3d_cb), {"rcnode", "simulator"},
              laser3dCommand(l3d, l3dx, l3d_cb, topic, sim) + rig, "etc/laser3d.conf", 0, -100);
  xml += node("camera", "commonbehavior:" + ep(c_cb), {"rcnode", "simulator"}, cam_cmd, "etc/camera.conf", 0, -30);
  xml += node("thermalcamera", "commonbehavior:" + ep(th_cb), {"rcnode", "simulator"},
              thermalCommand(th, th_cb, topic, sim) + rig, "etc/thermalcamera.conf", 0, 40);
  xml += node("differentialrobot", "commonbehavior:" + ep(dr_cb), {"rcnode", "simulator"},
              baseCommand(dr, gb, dr_cb, topic, sim) + rig, "etc/differentialrobot.conf", 0, 110);
  xml += node("fusion", "commonbehavior:" + ep(fu_cb), {"rcnode", "laser3d", "camera", "thermalcamera", "differentialrobot"},
              fusion_cmd, "etc/fusion.conf", 150, 0);
  xml += "</rcmanager>\n";
  file_ = dir_ + "/deploy.xml";  // run_under_xvfb.sh stops what this file started, even after a crash
  {
    QFile f(file_);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write(xml.toUtf8());
  }
  {
    rc::deploy::Options o;
    o.out_dir = out_.toStdString();
    o.start_timeout_s = 60;
    rc::deploy::Controller c(
        rc::deploy::Deployment::load(file_.toStdString()), o, [](const std::string& s) { std::printf("%s\n", s.c_str()); },
        [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); });
    QVERIFY2(c.up(), "the deployment did not come up (logs in RC_GUI_TEST_DIR/out/logs)");
  }

  // One sweep fused, as tests/integration/test_fusion.py does it: frames and odometry flowing,
  // then one turn of the table at 60 rpm; the hot threshold fixed at 30 degC (the automatic one
  // follows the hot wall up to about the child's own temperature).
  Ice::InitializationData init;
  init.properties = Ice::createProperties();
  init.properties->setProperty("Ice.MessageSizeMax", "65536");
  ic_ = Ice::initialize(init);
  fusion_ = Ice::uncheckedCast<rc::FusionPrx>(ic_->stringToProxy("fusion:" + ep(fu).toStdString())->ice_timeout(20000));
  auto waitFor = [&](const std::function<bool()>& ok, int seconds, const char* what) {
    QElapsedTimer t;
    t.start();
    while (!ok()) {
      if (t.elapsed() > seconds * 1000) return QString("no %1 within %2 s").arg(what).arg(seconds);
      QTest::qWait(200);
    }
    return QString();
  };
  QString e = waitFor([&] {
    const auto s = fusion_->getStatus();
    return s.thermalFramesReceived > 3 && s.rgbFramesReceived > 3 && s.odometryReceived > 10;
  }, 60, "frames and odometry at fusion");
  QVERIFY2(e.isEmpty(), qPrintable(e));
  fusion_->setHotThreshold(30.0f);
  auto laser = Ice::uncheckedCast<rc::Laser3DExtPrx>(ic_->stringToProxy("laser3dext:" + ep(l3dx).toStdString()));
  float period = 0;
  laser->sweep(0.0f, float(2 * M_PI), float(2 * M_PI), true, 1, period);
  e = waitFor([&] { return fusion_->getStatus().sweepsFused >= 1; }, 90, "fused sweep");
  QVERIFY2(e.isEmpty(), qPrintable(e));
  sweep_ = fusion_->getLastSweep();
  const rc::VictimSeq live = fusion_->getVictims();
  QCOMPARE(int(live.size()), 1);  // the child
  live_ = live[0];
  QVERIFY2(std::hypot(live_.x - 1.9, live_.y) < 0.15, "the child is where the scene has it (odometry = scene frame)");
  std::printf("live victim %d at (%.3f, %.3f, %.3f), sweep %d: %d points\n", live_.id, live_.x, live_.y, live_.z,
              sweep_.sweepId, sweep_.points);

  mapper_ = std::make_shared<FakeMapper>(sweep_);
  mapper_adapter_ = ic_->createObjectAdapterWithEndpoints("TestMapper", "tcp -h 127.0.0.1");
  mapper_adapter_->add(mapper_, Ice::stringToIdentity("mapper"));
  mapper_adapter_->activate();
  const int mapper_port =
      std::dynamic_pointer_cast<Ice::TCPEndpointInfo>(mapper_adapter_->getEndpoints().front()->getInfo())->port;

  rc::gui::ManagerConfig cfg;
  cfg.deployment_file = file_;
  cfg.out_dir = out_;
  cfg.laser = "laser3dext:" + ep(l3dx);
  cfg.camera = "cameraext:" + ep(cx);
  cfg.thermal = "thermalcamera:" + ep(th);
  cfg.odometry = "differentialrobot:" + ep(dr);
  cfg.fusion = "fusion:" + ep(fu);
  cfg.mapper = "mapper:" + ep(mapper_port);
  cfg.novelty.clear();
  w_ = std::make_unique<rc::gui::ManagerWindow>(cfg);
  w_->show();
  QVERIFY(QTest::qWaitForWindowExposed(w_.get()));
}

void TestManagerVictims::shot(const QString& name) {
  // The map dock, floated at a size where the boxes on the map can be read: the map, its victim
  // boxes, the frame label and the list.
  auto* dock = w_->findChild<QDockWidget*>("Fused map");
  QVERIFY(dock);
  if (!dock->isFloating()) {
    dock->setFloating(true);
    dock->resize(1100, 850);
  }
  // Hot and cold: the box must sit on the hot body in the map (the child, 33 degC, above 30).
  auto* mode = dock->findChild<QComboBox*>("mapMode");
  QVERIFY(mode);
  mode->setCurrentIndex(mode->findData(int(rc::gui::MapView::Mode::Binarised)));
  QCOMPARE(w_->mapView()->mode(), rc::gui::MapView::Mode::Binarised);
  QTest::qWait(300);  // laid out and painted
  QWidget* panel = dock->widget();
  const QString path = shots_ + "/" + name + ".png";
  QVERIFY2(panel->grab().save(path), qPrintable("cannot write " + path));
  std::printf("screenshot: %s\n", qPrintable(path));
}

// The known answer two ways: the row is what fusion's getVictimsPlaced returns for the mapper's
// poses (every field as the list prints it), and that is the live victim moved by C (the
// detector's voxels do not move with it: within 3 cm, as test_fusion.py's bound).
void TestManagerVictims::listShowsVictimsPlacedInTheMapFrame() {
  auto* list = w_->victimList();
  QTRY_VERIFY_WITH_TIMEOUT(list->source().frame == rc::gui::VictimSource::Frame::Map && list->rows() == 1, 30000);
  QVERIFY2(list->frameText().startsWith("map frame: fusion's getVictimsPlaced over the mapper's 1 sweep pose (1 fused), at "),
           qPrintable(list->frameText()));
  QVERIFY2(list->errorText().isEmpty(), qPrintable(list->errorText()));
  const rc::VictimSeq direct = fusion_->getVictimsPlaced(mapper_->posesNow());
  QCOMPARE(int(direct.size()), 1);
  const rc::Victim& v = direct[0];
  QCOMPARE(list->text(0, col("id")), QString::number(v.id));
  QCOMPARE(list->text(0, col("x (m)")), fixed2(v.x));
  QCOMPARE(list->text(0, col("y (m)")), fixed2(v.y));
  QCOMPARE(list->text(0, col("z (m)")), fixed2(v.z));
  QCOMPARE(list->text(0, col("extent (m)")), QString("%1 x %2 x %3").arg(fixed2(v.lengthM), fixed2(v.widthM), fixed2(v.heightM)));
  QCOMPARE(list->text(0, col("posture")), QString::fromStdString(v.posture));
  QCOMPARE(list->text(0, col("peak °C")), QString::number(v.peakC, 'f', 1));
  QCOMPARE(list->text(0, col("mean °C")), QString::number(v.meanC, 'f', 1));
  QCOMPARE(list->text(0, col("confidence")), QString::number(v.confidence, 'f', 2));
  QCOMPARE(list->text(0, col("sweeps")), QString::number(v.seenStampsUs.size()));
  QCOMPARE(list->text(0, col("points")), QString::number(v.points));
  double want[3];
  apply(correction(), live_.x, live_.y, live_.z, want);
  const double err = std::sqrt((v.x - want[0]) * (v.x - want[0]) + (v.y - want[1]) * (v.y - want[1]) + (v.z - want[2]) * (v.z - want[2]));
  std::printf("placed victim %d at (%.3f, %.3f, %.3f): %.4f m from the live one moved by C (%.3f, %.3f, %.3f)\n", v.id,
              v.x, v.y, v.z, err, want[0], want[1], want[2]);
  QVERIFY(err < 0.03);
  // The list's x, y are C's, not the odometry frame's: 0.7 m and more apart.
  QVERIFY(std::abs(list->text(0, col("x (m)")).toDouble() - live_.x) > 0.5);
  // The map's box is the same victim, in the same frame as the map (the fake mapper's, moved by C).
  QCOMPARE(w_->mapView()->victimMarkers(), 1);
  QTRY_VERIFY_WITH_TIMEOUT(w_->mapView()->points() > 1000, 10000);
  QCOMPARE(rc::gui::remoteCallsOnGuiThread(), 0);
  shot("victims-map-frame");
  // The same poses again: not placed again (the list is up to date), though the poses are polled.
  const int calls = mapper_->sweepPoseCalls();
  const QString text = list->frameText();
  QTRY_VERIFY_WITH_TIMEOUT(mapper_->sweepPoseCalls() >= calls + 2, 10000);
  QCOMPARE(list->frameText(), text);
}

// Poses that are not rigid: fusion's getVictimsPlaced raises InvalidArgument "poses"; the error is
// shown and the rows stay the last good ones (map frame).
void TestManagerVictims::refusedPlacementKeepsTheLastGoodList() {
  auto* list = w_->victimList();
  const QString x = list->text(0, col("x (m)"));
  mapper_->setMode(FakeMapper::Mode::NotRigid);
  QTRY_VERIFY_WITH_TIMEOUT(!list->errorText().isEmpty(), 30000);
  QVERIFY2(list->errorText().startsWith("getVictimsPlaced refused: invalid argument 'poses': "), qPrintable(list->errorText()));
  QVERIFY2(list->errorText().endsWith("; the list is the last good one"), qPrintable(list->errorText()));
  QVERIFY(list->frameText().startsWith("map frame: "));
  QCOMPARE(list->rows(), 1);
  QCOMPARE(list->text(0, col("x (m)")), x);
  std::printf("refused: %s\n", qPrintable(list->errorText()));
  shot("victims-refused");
  // The refusal is for these poses: the next good ones place again and clear the error.
  mapper_->setMode(FakeMapper::Mode::Shift);
  QTRY_VERIFY_WITH_TIMEOUT(list->errorText().isEmpty(), 30000);
  QCOMPARE(list->text(0, col("x (m)")), x);
}

// The mapper answers but has mapped nothing: fusion's live victims, odometry frame, said so.
void TestManagerVictims::withoutSweepPosesTheListIsTheOdometryFrame() {
  auto* list = w_->victimList();
  mapper_->setMode(FakeMapper::Mode::Empty);
  QTRY_VERIFY_WITH_TIMEOUT(list->source().frame == rc::gui::VictimSource::Frame::Odometry, 30000);
  QCOMPARE(list->frameText(), QString("odometry frame (mapper unavailable): the mapper has mapped no sweep yet; "
                                      "fusion's live tracker (getVictims)"));
  QVERIFY(list->errorText().isEmpty());
  QCOMPARE(list->rows(), 1);
  QCOMPARE(list->text(0, col("id")), QString::number(live_.id));
  QCOMPARE(list->text(0, col("x (m)")), fixed2(live_.x));
  QCOMPARE(list->text(0, col("y (m)")), fixed2(live_.y));
  // Poses again: back to the map frame at once.
  mapper_->setMode(FakeMapper::Mode::Shift);
  QTRY_VERIFY_WITH_TIMEOUT(list->source().frame == rc::gui::VictimSource::Frame::Map, 30000);
  double want[3];
  apply(correction(), live_.x, live_.y, live_.z, want);
  QVERIFY(std::abs(list->text(0, col("x (m)")).toDouble() - want[0]) < 0.035);
}

// The mapper gone (connection refused): the odometry frame, with the reason.
void TestManagerVictims::mapperGoneTheListIsTheOdometryFrame() {
  auto* list = w_->victimList();
  mapper_adapter_->destroy();
  QTRY_VERIFY_WITH_TIMEOUT(list->source().frame == rc::gui::VictimSource::Frame::Odometry, 30000);
  QCOMPARE(list->frameText(), QString("odometry frame (mapper unavailable): mapper: not running (connection refused); "
                                      "fusion's live tracker (getVictims)"));
  QCOMPARE(list->rows(), 1);
  QCOMPARE(list->text(0, col("x (m)")), fixed2(live_.x));
  QCOMPARE(rc::gui::remoteCallsOnGuiThread(), 0);
  shot("victims-odometry-fallback");
}

void TestManagerVictims::cleanupTestCase() {
  w_.reset();
  if (ic_) ic_->destroy();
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
}

int main(int argc, char** argv) {
  if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY") && !std::getenv("QT_QPA_PLATFORM")) {
    std::printf("SKIP: no display; run through tests/gui/run_under_xvfb.sh (needs Xvfb)\n");
    return 77;
  }
  QApplication app(argc, argv);
  TestManagerVictims t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_manager_victims.moc"

#include "workers.hpp"

#include <CommonBehavior.h>
#include <DifferentialRobot.h>
#include <Ice/Ice.h>
#include <RcCamera.h>
#include <RcFusion.h>
#include <RcLaser.h>
#include <RcMapper.h>
#include <RcNovelty.h>

#include <Ice/Instrumentation.h>

#include <Eigen/Geometry>
#include <QCoreApplication>
#include <QElapsedTimer>
#include <QTime>
#include <QThread>
#include <QTimer>
#include <cmath>
#include <mutex>
#include <rc/deploy/probe.hpp>
#include <rc/runtime/pose.hpp>

namespace rc::gui {
namespace {

std::atomic<int> g_gui_calls{0};
std::mutex g_gui_mutex;
QString g_gui_last;

// Counts the invocations that start on the GUI thread (Ice asks for an invocation observer in the
// calling thread, before anything is sent); observes nothing else.
class GuiThreadCalls : public Ice::Instrumentation::CommunicatorObserver {
 public:
  std::shared_ptr<Ice::Instrumentation::Observer> getConnectionEstablishmentObserver(
      const std::shared_ptr<Ice::Endpoint>&, const std::string&) override {
    return nullptr;
  }
  std::shared_ptr<Ice::Instrumentation::Observer> getEndpointLookupObserver(const std::shared_ptr<Ice::Endpoint>&) override {
    return nullptr;
  }
  std::shared_ptr<Ice::Instrumentation::ConnectionObserver> getConnectionObserver(
      const std::shared_ptr<Ice::ConnectionInfo>&, const std::shared_ptr<Ice::Endpoint>&,
      Ice::Instrumentation::ConnectionState, const std::shared_ptr<Ice::Instrumentation::ConnectionObserver>&) override {
    return nullptr;
  }
  std::shared_ptr<Ice::Instrumentation::ThreadObserver> getThreadObserver(
      const std::string&, const std::string&, Ice::Instrumentation::ThreadState,
      const std::shared_ptr<Ice::Instrumentation::ThreadObserver>&) override {
    return nullptr;
  }
  std::shared_ptr<Ice::Instrumentation::InvocationObserver> getInvocationObserver(
      const std::shared_ptr<Ice::ObjectPrx>& prx, const std::string& operation, const Ice::Context&) override {
    const auto* app = QCoreApplication::instance();
    if (app && QThread::currentThread() == app->thread()) {
      ++g_gui_calls;
      std::lock_guard<std::mutex> lock(g_gui_mutex);
      g_gui_last = QString::fromStdString(operation + " on " + (prx ? prx->ice_toString() : std::string("?")));
    }
    return nullptr;
  }
  std::shared_ptr<Ice::Instrumentation::DispatchObserver> getDispatchObserver(const Ice::Current&, int) override {
    return nullptr;
  }
  void setObserverUpdater(const std::shared_ptr<Ice::Instrumentation::ObserverUpdater>&) override {}
};

template <class Prx>
std::shared_ptr<Prx> proxy(const Ice::CommunicatorPtr& ic, const std::string& s, int timeout_ms) {
  auto base = ic->stringToProxy(s);
  if (!base) return nullptr;
  return Ice::uncheckedCast<Prx>(base->ice_timeout(timeout_ms)->ice_invocationTimeout(4 * timeout_ms));
}

QString firstLine(const std::string& s, int max = 160) { return QString::fromStdString(s).section('\n', 0, 0).left(max); }

QString why(const std::exception& e) { return describeFailure(e); }

}  // namespace

std::shared_ptr<Ice::Communicator> makeClientCommunicator() {
  Ice::InitializationData init;
  init.properties = Ice::createProperties();
  // Short timeouts and no retries: a client of the GUI must fail fast, not wait.
  init.properties->setProperty("Ice.RetryIntervals", "-1");
  init.properties->setProperty("Ice.Warn.Connections", "0");
  init.properties->setProperty("Ice.MessageSizeMax", "65536");
  init.observer = std::make_shared<GuiThreadCalls>();
  return Ice::initialize(init);
}

int remoteCallsOnGuiThread() { return g_gui_calls.load(); }

QString lastRemoteCallOnGuiThread() {
  std::lock_guard<std::mutex> lock(g_gui_mutex);
  return g_gui_last;
}

QString describeFailure(const std::exception& e) {
  if (auto* x = dynamic_cast<const rc::HardwareFailed*>(&e)) return "hardware failed: " + firstLine(x->reason);
  if (auto* x = dynamic_cast<const rc::NotAvailable*>(&e)) return "not available: " + firstLine(x->reason);
  if (auto* x = dynamic_cast<const rc::InvalidArgument*>(&e))
    return "invalid argument '" + QString::fromStdString(x->argument) + "': " + firstLine(x->reason);
  if (auto* x = dynamic_cast<const RoboCompGenericBase::HardwareFailedException*>(&e))
    return "hardware failed: " + firstLine(x->what);
  if (auto* x = dynamic_cast<const Ice::UserException*>(&e)) return "refused with " + QString::fromStdString(x->ice_id());
  if (dynamic_cast<const Ice::ConnectionRefusedException*>(&e)) return "not running (connection refused)";
  if (dynamic_cast<const Ice::ConnectTimeoutException*>(&e)) return "no answer (connect timeout)";
  if (dynamic_cast<const Ice::InvocationTimeoutException*>(&e)) return "no answer (invocation timeout)";
  if (dynamic_cast<const Ice::TimeoutException*>(&e)) return "no answer (timeout)";
  if (dynamic_cast<const Ice::CommunicatorDestroyedException*>(&e)) return "the manager is closing";
  if (auto* x = dynamic_cast<const Ice::ObjectNotExistException*>(&e))
    return "no object '" + QString::fromStdString(x->id.name) + "' there (another component on that port?)";
  if (dynamic_cast<const Ice::OperationNotExistException*>(&e)) return "operation not served there (another interface?)";
  if (dynamic_cast<const Ice::ConnectionLostException*>(&e)) return "connection lost (the component went away)";
  if (auto* x = dynamic_cast<const Ice::UnknownException*>(&e)) return "failed inside the component: " + firstLine(x->unknown);
  if (auto* x = dynamic_cast<const Ice::Exception*>(&e)) return QString::fromStdString(x->ice_id()) + ": " + firstLine(e.what(), 120);
  return firstLine(e.what());
}

// ---------------------------------------------------------------- ProbeWorker
ProbeWorker::ProbeWorker(QStringList aliases, QStringList endpoints, int timeout_ms, int period_ms)
    : aliases_(std::move(aliases)), endpoints_(std::move(endpoints)), timeout_ms_(timeout_ms), period_ms_(period_ms) {}
ProbeWorker::~ProbeWorker() = default;

void ProbeWorker::begin() {
  probe_ = std::make_unique<rc::deploy::Probe>(timeout_ms_);
  timer_ = new QTimer(this);
  timer_->setInterval(period_ms_);
  connect(timer_, &QTimer::timeout, this, &ProbeWorker::round);
  timer_->start();
  round();
}

void ProbeWorker::round() {
  for (int i = 0; i < aliases_.size(); ++i) {
    std::string reason;
    const bool ok = probe_->ping(endpoints_[i].toStdString(), &reason);
    emit probed(aliases_[i], ok, QString::fromStdString(reason));
  }
  emit roundDone();
}

// ---------------------------------------------------------------- OpsWorker
OpsWorker::OpsWorker(rc::deploy::Deployment d, rc::deploy::Options o) {
  c_ = std::make_unique<rc::deploy::Controller>(
      std::move(d), std::move(o), [this](const std::string& s) { emit message(QString::fromStdString(s), false); },
      [this](const std::string& s) { emit message(QString::fromStdString(s), true); });
  c_->setInterrupt(&interrupted_);
}
OpsWorker::~OpsWorker() = default;

static std::vector<std::string> toStd(const QStringList& l) {
  std::vector<std::string> v;
  for (const auto& s : l) v.push_back(s.toStdString());
  return v;
}

void OpsWorker::up(const QStringList& aliases) {
  emit busyChanged(true);
  try {
    c_->up(toStd(aliases));
  } catch (const std::exception& e) {
    emit message(QString("up failed: ") + e.what(), true);
  }
  emit busyChanged(false);
}

void OpsWorker::down(const QStringList& aliases) {
  emit busyChanged(true);
  try {
    c_->down(toStd(aliases));
  } catch (const std::exception& e) {
    emit message(QString("down failed: ") + e.what(), true);
  }
  emit busyChanged(false);
}

void OpsWorker::restart(const QStringList& aliases) {
  emit busyChanged(true);
  try {
    c_->down(toStd(aliases));
    c_->up(toStd(aliases));
  } catch (const std::exception& e) {
    emit message(QString("restart failed: ") + e.what(), true);
  }
  emit busyChanged(false);
}

// ---------------------------------------------------------------- CommonBehaviorWorker
struct CommonBehaviorWorker::Impl {
  const std::shared_ptr<Ice::Communicator> ic = makeClientCommunicator();
  ~Impl() { ic->destroy(); }
  std::shared_ptr<RoboCompCommonBehavior::CommonBehaviorPrx> cb(const QString& ep) {
    return proxy<RoboCompCommonBehavior::CommonBehaviorPrx>(ic, ep.toStdString(), 500);
  }
};

CommonBehaviorWorker::CommonBehaviorWorker() : impl_(std::make_unique<Impl>()) {}
CommonBehaviorWorker::~CommonBehaviorWorker() = default;
void CommonBehaviorWorker::interrupt() { impl_->ic->destroy(); }

void CommonBehaviorWorker::fetch(const QString& alias, const QString& endpoint) {
  try {
    auto cb = impl_->cb(endpoint);
    const int period = cb->getPeriod();
    QVector<CbParam> params;
    for (const auto& [name, p] : cb->getParameterList())
      params.push_back(
          {QString::fromStdString(name), QString::fromStdString(p.value), QString::fromStdString(p.type), p.editable});
    emit fetched(alias, true, period, params, {});
  } catch (const std::exception& e) {
    emit fetched(alias, false, 0, {}, why(e));
  }
}

void CommonBehaviorWorker::setPeriod(const QString& alias, const QString& endpoint, int period_ms) {
  try {
    impl_->cb(endpoint)->setPeriod(period_ms);
  } catch (const std::exception& e) {
    emit notice(alias + ": setPeriod(" + QString::number(period_ms) + " ms) failed: " + why(e), true);
    emit fetched(alias, false, 0, {}, "setPeriod: " + why(e));
    return;
  }
  emit notice(alias + ": period set to " + QString::number(period_ms) + " ms", false);
  fetch(alias, endpoint);
}

void CommonBehaviorWorker::setParameters(const QString& alias, const QString& endpoint,
                                         const QVector<CbParam>& params) {
  try {
    RoboCompCommonBehavior::ParameterList l;
    for (const auto& p : params) l[p.name.toStdString()] = {p.editable, p.value.toStdString(), p.type.toStdString()};
    impl_->cb(endpoint)->setParameterList(l);
  } catch (const std::exception& e) {
    emit notice(alias + ": setParameterList failed: " + why(e), true);
    emit fetched(alias, false, 0, {}, "setParameterList: " + why(e));
    return;
  }
  emit notice(alias + ": parameters sent (" + QString::number(params.size()) + ")", false);
  fetch(alias, endpoint);
}

// ---------------------------------------------------------------- SensorWorker
struct SensorWorker::Impl {
  const std::shared_ptr<Ice::Communicator> ic = makeClientCommunicator();
  ~Impl() { ic->destroy(); }
  std::shared_ptr<rc::Laser3DExtPrx> laser;
  std::shared_ptr<rc::CameraExtPrx> camera;
  std::shared_ptr<rc::ThermalCameraPrx> thermal;
  std::shared_ptr<RoboCompDifferentialRobot::DifferentialRobotPrx> base;
  std::optional<rc::LaserInfo> info;
  int last_sweep = -1;
  long long last_frame = -1;
  bool connected = false;
  QString last_why;
};

SensorWorker::SensorWorker(Kind kind, QString proxy, int period_ms)
    : kind_(kind), proxy_(std::move(proxy)), period_ms_(period_ms), impl_(std::make_unique<Impl>()) {}
SensorWorker::~SensorWorker() = default;
void SensorWorker::interrupt() { impl_->ic->destroy(); }

void SensorWorker::begin() {
  const auto ic = impl_->ic;
  const std::string s = proxy_.toStdString();
  try {
    switch (kind_) {
      case Kind::Laser:
        impl_->laser = proxy<rc::Laser3DExtPrx>(ic, s, 500);
        break;
      case Kind::Camera:
        impl_->camera = proxy<rc::CameraExtPrx>(ic, s, 500);
        break;
      case Kind::Thermal:
        impl_->thermal = proxy<rc::ThermalCameraPrx>(ic, s, 500);
        break;
      case Kind::Odometry:
        impl_->base = proxy<RoboCompDifferentialRobot::DifferentialRobotPrx>(ic, s, 500);
        break;
    }
  } catch (const std::exception& e) {
    emit connection(false, "bad proxy: " + why(e));
    return;
  }
  timer_ = new QTimer(this);
  timer_->setInterval(period_ms_);
  connect(timer_, &QTimer::timeout, this, &SensorWorker::poll);
  timer_->start();
  poll();
}

void SensorWorker::startSweep(float min_rad, float max_rad, float speed_rad_s) {
  if (!impl_->laser) {
    emit notice("laser sweep refused: no laser proxy (" + proxy_ + ")", true);
    return;
  }
  try {
    float period = 0;
    impl_->laser->sweep(min_rad, max_rad, speed_rad_s, false, 0, period);
    emit notice(QString("laser: sweeping %1..%2 rad at %3 rad/s (%4 s a sweep)")
                    .arg(min_rad, 0, 'f', 2)
                    .arg(max_rad, 0, 'f', 2)
                    .arg(speed_rad_s, 0, 'f', 2)
                    .arg(period, 0, 'f', 2),
                false);
  } catch (const std::exception& e) {
    emit notice("laser sweep refused: " + why(e), true);
    emit connection(impl_->connected, "sweep: " + why(e));
  }
}

void SensorWorker::poll() {
  auto report = [this](bool ok, const QString& w) {
    if (ok != impl_->connected || w != impl_->last_why) emit connection(ok, w);
    impl_->connected = ok;
    impl_->last_why = w;
  };
  try {
    switch (kind_) {
      case Kind::Laser: {
        if (!impl_->info) impl_->info = impl_->laser->getInfo();
        rc::Sweep sw;
        try {
          sw = impl_->laser->getLastSweep();
        } catch (const rc::NotAvailable&) {
          report(true, "no sweep yet");
          return;
        }
        report(true, {});
        if (sw.sweepId == impl_->last_sweep || sw.lines <= 0 || sw.beams <= 0) return;
        impl_->last_sweep = sw.sweepId;
        const int beams = sw.beams;
        QVector<QPointF> line;
        const size_t base = size_t(sw.lines - 1) * beams;
        for (int i = 0; i < beams && base + i < sw.rangesM.size(); ++i)
          line.push_back({sw.angleMinRad + i * sw.angleStepRad, sw.rangesM[base + i]});
        emit laserLine(line);
        // p_head = T_head_joint * Rot(axis, q) * T_joint_laser * [r cos b, r sin b, 0]
        const auto& k = impl_->info->kinematics;
        const Eigen::Isometry3d H = rc::runtime::fromSlice(k.headFromJoint), J = rc::runtime::fromSlice(k.jointFromLaser);
        const Eigen::Vector3d axis = Eigen::Vector3d(k.axisX, k.axisY, k.axisZ).normalized();
        const size_t n = std::min(sw.rangesM.size(), sw.jointRad.size());
        const size_t stride = std::max<size_t>(1, n / 60000);
        QVector<QVector3D> pts;
        pts.reserve(int(n / stride) + 1);
        for (size_t j = 0; j < n; j += stride) {
          const double r = sw.rangesM[j];
          if (!(r > 0)) continue;
          const double b = sw.angleMinRad + double(j % beams) * sw.angleStepRad;
          const Eigen::Vector3d p = H * (Eigen::AngleAxisd(sw.jointRad[j], axis) *
                                         (J * Eigen::Vector3d(r * std::cos(b), r * std::sin(b), 0)));
          pts.push_back(QVector3D(float(p.x()), float(p.y()), float(p.z())));
        }
        emit cloud(pts);
        break;
      }
      case Kind::Camera: {
        const rc::RgbFrame f = impl_->camera->getLastFrame();
        report(true, {});
        if (f.frameId == impl_->last_frame) return;
        impl_->last_frame = f.frameId;
        const int w = f.intrinsics.width, h = f.intrinsics.height;
        if (w <= 0 || h <= 0 || f.bgr.size() < size_t(w) * h * 3) return;
        QImage img(f.bgr.data(), w, h, w * 3, QImage::Format_BGR888);
        emit rgbFrame(img.copy());
        break;
      }
      case Kind::Thermal: {
        const rc::ThermalFrame f = impl_->thermal->getLastFrame();
        report(true, {});
        if (f.frameId == impl_->last_frame) return;
        impl_->last_frame = f.frameId;
        const int w = f.intrinsics.width, h = f.intrinsics.height;
        if (w <= 0 || h <= 0 || f.temperatureC.size() < size_t(w) * h) return;
        emit thermalFrame(w, h, QVector<float>(f.temperatureC.begin(), f.temperatureC.begin() + w * h));
        break;
      }
      case Kind::Odometry: {
        RoboCompGenericBase::TBaseState s;
        impl_->base->getBaseState(s);
        report(true, {});
        // RoboComp's base state: mm in the x-z plane, alpha about the vertical.
        emit odometry(s.x / 1000.0, s.z / 1000.0, s.alpha);
        break;
      }
    }
  } catch (const rc::NotAvailable&) {
    report(true, "no data yet");
  } catch (const std::exception& e) {
    report(false, why(e));
  }
}

// ---------------------------------------------------------------- MapWorker
VictimRow victimRow(const rc::Victim& v) {
  VictimRow r;
  r.id = v.id;
  r.position = QVector3D(float(v.x), float(v.y), float(v.z));
  r.extent = QVector3D(float(v.lengthM), float(v.widthM), float(v.heightM));
  r.box = QVector3D(float(v.sizeX), float(v.sizeY), float(v.sizeZ));
  r.posture = QString::fromStdString(v.posture);
  r.peak_c = v.peakC;
  r.mean_c = v.meanC;
  r.confidence = v.confidence;
  r.sweeps = int(v.seenStampsUs.size());
  r.points = v.points;
  return r;
}

struct MapWorker::Impl {
  const std::shared_ptr<Ice::Communicator> ic = makeClientCommunicator();
  ~Impl() { ic->destroy(); }
  std::shared_ptr<rc::MapperPrx> mapper;
  std::shared_ptr<rc::FusionPrx> fusion;
  std::shared_ptr<rc::NoveltyDetectorPrx> novelty;
  int map_revision = -1, sweep_id = -1;
  double novelty_stamp = -1;
  QVector<MapMarker> novelties;
  bool connected = false;
  QString last_why;
};

MapWorker::MapWorker(QString mapper, QString fusion, QString novelty, int period_ms)
    : mapper_(std::move(mapper)),
      fusion_(std::move(fusion)),
      novelty_(std::move(novelty)),
      period_ms_(period_ms),
      impl_(std::make_unique<Impl>()) {}
MapWorker::~MapWorker() = default;
void MapWorker::interrupt() { impl_->ic->destroy(); }

void MapWorker::begin() {
  const auto ic = impl_->ic;
  try {
    // The map can be tens of MB: a longer invocation timeout than the sensors', still bounded.
    if (!mapper_.isEmpty()) impl_->mapper = proxy<rc::MapperPrx>(ic, mapper_.toStdString(), 2000);
    if (!fusion_.isEmpty()) impl_->fusion = proxy<rc::FusionPrx>(ic, fusion_.toStdString(), 2000);
    if (!novelty_.isEmpty()) impl_->novelty = proxy<rc::NoveltyDetectorPrx>(ic, novelty_.toStdString(), 2000);
  } catch (const std::exception& e) {
    emit connection(false, "bad proxy: " + why(e));
    return;
  }
  timer_ = new QTimer(this);
  timer_->setInterval(period_ms_);
  connect(timer_, &QTimer::timeout, this, &MapWorker::poll);
  timer_->start();
  poll();
}

namespace {
QVector<QVector3D> toPoints(const std::vector<float>& xyz, size_t n, size_t stride) {
  QVector<QVector3D> pts;
  pts.reserve(int(n / stride) + 1);
  for (size_t i = 0; i < n; i += stride) pts.push_back(QVector3D(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
  return pts;
}
}  // namespace

void MapWorker::poll() {
  QStringList down;
  bool any = false;
  float hot_c = NAN;
  constexpr size_t kMaxPoints = 400000;  // what the view draws; the map itself stays whole
  if (impl_->fusion) {
    try {
      const rc::FusionStatus st = impl_->fusion->getStatus();
      any = true;
      hot_c = st.hotThresholdC;
      // Without a mapper the view shows fusion's last sweep.
      if (!impl_->mapper && st.sweepsFused > 0 && st.lastSweepId != impl_->sweep_id) {
        const rc::FusedSweep sw = impl_->fusion->getLastSweep();
        impl_->sweep_id = sw.sweepId;
        const size_t n = std::min<size_t>(sw.points, sw.xyzWorld.size() / 3);
        const size_t stride = std::max<size_t>(1, n / kMaxPoints);
        QVector<QRgb> rgb;
        QVector<float> t;
        for (size_t i = 0; i < n; i += stride) {
          rgb.push_back(3 * i + 2 < sw.rgb.size() ? qRgb(sw.rgb[3 * i], sw.rgb[3 * i + 1], sw.rgb[3 * i + 2]) : qRgb(0, 0, 0));
          t.push_back(i < sw.temperatureC.size() ? sw.temperatureC[i] : NAN);
        }
        emit map(toPoints(sw.xyzWorld, n, stride), rgb, t, sw.hotThresholdC);
      }
    } catch (const rc::NotAvailable&) {
      any = true;
    } catch (const std::exception& e) {
      down << "fusion: " + why(e);
    }
  }
  if (impl_->mapper) {
    try {
      const rc::MapperStatus st = impl_->mapper->getStatus();
      any = true;
      if (st.revision != impl_->map_revision && st.mapPoints > 0) {
        const rc::MapCloud m = impl_->mapper->getMap();
        impl_->map_revision = m.revision;
        const size_t n = std::min<size_t>(m.points, m.xyz.size() / 3);
        const size_t stride = std::max<size_t>(1, n / kMaxPoints);
        QVector<QRgb> rgb;
        QVector<float> t;
        for (size_t i = 0; i < n; i += stride) {
          rgb.push_back(3 * i + 2 < m.rgb.size() ? qRgb(m.rgb[3 * i], m.rgb[3 * i + 1], m.rgb[3 * i + 2]) : qRgb(0, 0, 0));
          t.push_back(i < m.temperatureC.size() ? m.temperatureC[i] : NAN);
        }
        emit map(toPoints(m.xyz, n, stride), rgb, t, hot_c);
        QVector<QVector3D> path;
        for (const auto& k : impl_->mapper->getPoses())
          path.push_back(QVector3D(k.worldFromRobot.tx, k.worldFromRobot.ty, k.worldFromRobot.tz));
        emit this->path(path);
      }
    } catch (const rc::NotAvailable&) {
      any = true;
    } catch (const std::exception& e) {
      down << "mapper: " + why(e);
    }
  }
  if (impl_->novelty) {
    try {
      const rc::NoveltyReport r = impl_->novelty->getLastReport();
      any = true;
      if (double(r.stampUs) != impl_->novelty_stamp) {
        impl_->novelty_stamp = double(r.stampUs);
        QVector<MapMarker> v;
        for (const auto& n : r.novelties) {
          // The object's extent from its points (the superquadric's axes are in its own frame).
          QVector3D lo(INFINITY, INFINITY, INFINITY), hi(-INFINITY, -INFINITY, -INFINITY);
          for (size_t i = 0; i + 2 < n.xyz.size(); i += 3) {
            const QVector3D q(n.xyz[i], n.xyz[i + 1], n.xyz[i + 2]);
            lo = QVector3D(std::min(lo.x(), q.x()), std::min(lo.y(), q.y()), std::min(lo.z(), q.z()));
            hi = QVector3D(std::max(hi.x(), q.x()), std::max(hi.y(), q.y()), std::max(hi.z(), q.z()));
          }
          const QVector3D c(n.cx, n.cy, n.cz);
          const QVector3D size = n.xyz.empty() ? QVector3D(2 * n.shape.a1, 2 * n.shape.a2, 2 * n.shape.a3) : hi - lo;
          v.push_back({n.xyz.empty() ? c : (lo + hi) / 2, size,
                       QString("%1 %2 (%3 pts)").arg(n.appeared ? "new" : "gone").arg(n.id).arg(n.points),
                       n.appeared ? MapMarker::Kind::Appeared : MapMarker::Kind::Disappeared});
        }
        impl_->novelties = v;
      }
    } catch (const rc::NotAvailable&) {
      any = true;
    } catch (const std::exception& e) {
      down << "novelty: " + why(e);
    }
  }
  emit markers(impl_->novelties);
  const QString w = down.join("; ");
  if (any != impl_->connected || w != impl_->last_why) emit connection(any, any ? w : (w.isEmpty() ? "no proxies" : w));
  impl_->connected = any;
  impl_->last_why = w;
}


// ---------------------------------------------------------------- VictimWorker
namespace {
QVector<VictimRow> victimRows(const rc::VictimSeq& seq) {
  QVector<VictimRow> rows;
  for (const auto& v : seq) rows.push_back(victimRow(v));
  return rows;
}
bool sameThreshold(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }
}  // namespace

struct VictimWorker::Impl {
  const std::shared_ptr<Ice::Communicator> ic = makeClientCommunicator();
  ~Impl() { ic->destroy(); }
  std::shared_ptr<rc::MapperPrx> mapper;
  std::shared_ptr<rc::FusionPrx> fusion, fusion_placed;  // the latter: getVictimsPlaced's long timeout
  VictimSource shown;                                   // what the list says now
  // The input of the last getVictimsPlaced that answered or was refused (a refusal is not retried
  // until it changes) and when the next may start.
  bool have_key = false;
  rc::SweepPoseSeq poses;
  float hot_c = NAN;
  QElapsedTimer clock;
  qint64 next_placed_ms = 0;
};

VictimWorker::VictimWorker(QString mapper, QString fusion, int period_ms, double placed_cost_factor, int placed_timeout_ms)
    : mapper_(std::move(mapper)),
      fusion_(std::move(fusion)),
      period_ms_(period_ms),
      cost_factor_(placed_cost_factor),
      placed_timeout_ms_(placed_timeout_ms),
      impl_(std::make_unique<Impl>()) {}
VictimWorker::~VictimWorker() = default;
void VictimWorker::interrupt() { impl_->ic->destroy(); }

void VictimWorker::begin() {
  const auto ic = impl_->ic;
  impl_->clock.start();
  try {
    if (!mapper_.isEmpty()) impl_->mapper = proxy<rc::MapperPrx>(ic, mapper_.toStdString(), 2000);
    if (!fusion_.isEmpty()) {
      impl_->fusion = proxy<rc::FusionPrx>(ic, fusion_.toStdString(), 2000);
      if (impl_->fusion) impl_->fusion_placed = impl_->fusion->ice_invocationTimeout(placed_timeout_ms_);
    }
  } catch (const std::exception& e) {
    VictimSource s;
    s.text = "victims: bad proxy: " + why(e);
    impl_->shown = s;
    emit source(s);
    return;
  }
  timer_ = new QTimer(this);
  timer_->setInterval(period_ms_);
  connect(timer_, &QTimer::timeout, this, &VictimWorker::poll);
  timer_->start();
  poll();
}

void VictimWorker::poll() {
  Impl& m = *impl_;
  auto show = [&](const VictimSource& s) {
    if (s.frame == m.shown.frame && s.text == m.shown.text && s.error == m.shown.error) return;
    m.shown = s;
    emit source(s);
  };
  // A failure keeps the rows shown and says so.
  auto failed = [&](const QString& what) {
    VictimSource s = m.shown;
    s.error = what + (m.shown.frame == VictimSource::Frame::None ? QString() : QString("; the list is the last good one"));
    show(s);
  };
  if (!m.fusion) {
    VictimSource s;
    s.text = "victims: no fusion proxy";
    show(s);
    return;
  }
  rc::FusionStatus st;
  try {
    st = m.fusion->getStatus();
  } catch (const std::exception& e) {
    failed("fusion: " + why(e));
    m.have_key = false;  // fusion back (perhaps restarted, its evidence gone): place again
    return;
  }
  // The mapper's pose of every mapped sweep; without them, the odometry frame.
  rc::SweepPoseSeq poses;
  QString no_mapper;
  if (!m.mapper) {
    no_mapper = "no mapper proxy";
  } else {
    try {
      poses = m.mapper->getSweepPoses();
      if (poses.empty()) no_mapper = "the mapper has mapped no sweep yet";
    } catch (const std::exception& e) {
      no_mapper = "mapper: " + why(e);
    }
  }
  if (!no_mapper.isEmpty()) {
    try {
      emit victims(victimRows(m.fusion->getVictims()));
      VictimSource s;
      s.frame = VictimSource::Frame::Odometry;
      s.text = "odometry frame (mapper unavailable): " + no_mapper + "; fusion's live tracker (getVictims)";
      show(s);
      m.have_key = false;  // the mapper back: place at once
    } catch (const std::exception& e) {
      failed("fusion getVictims: " + why(e));
    }
    return;
  }
  const bool same = m.have_key && sameThreshold(st.hotThresholdC, m.hot_c) && poses == m.poses;  // Slice structs compare field by field (ice_tuple)
  if ((same && m.shown.frame == VictimSource::Frame::Map) || m.clock.elapsed() < m.next_placed_ms) return;
  if (same && !m.shown.error.isEmpty()) return;  // refused for this very input: wait for it to change
  QElapsedTimer t;
  t.start();
  try {
    const rc::VictimSeq placed = m.fusion_placed->getVictimsPlaced(poses);
    const double dt = t.nsecsElapsed() * 1e-9;
    emit victims(victimRows(placed));
    VictimSource s;
    s.frame = VictimSource::Frame::Map;
    s.poses = int(poses.size());
    s.seconds = dt;
    s.sweeps_fused = st.sweepsFused;
    s.text = QString("map frame: fusion's getVictimsPlaced over the mapper's %1 sweep pose%2 (%3 fused), at %4 (took %5)")
                 .arg(poses.size())
                 .arg(poses.size() == 1 ? "" : "s")
                 .arg(st.sweepsFused)
                 .arg(QTime::currentTime().toString("HH:mm:ss"))
                 .arg(dt < 1 ? QString("%1 ms").arg(std::max(1, int(std::lround(1000 * dt))))
                             : QString("%1 s").arg(dt, 0, 'f', dt < 10 ? 2 : 1));
    show(s);
    emit this->placed(int(poses.size()), st.sweepsFused, int(placed.size()), dt);
    m.next_placed_ms = m.clock.elapsed() + qint64(std::max<double>(period_ms_, 1000 * cost_factor_ * dt));
  } catch (const rc::InvalidArgument& e) {
    failed("getVictimsPlaced refused: " + why(e));
  } catch (const rc::NotAvailable& e) {
    failed("getVictimsPlaced refused: " + why(e));
  } catch (const std::exception& e) {
    // Not the input's fault (a timeout, fusion gone): tried again, as long after as it took.
    failed("fusion getVictimsPlaced: " + why(e));
    m.have_key = false;
    m.next_placed_ms = m.clock.elapsed() + qint64(std::max<double>(period_ms_, cost_factor_ * t.elapsed()));
    return;
  }
  m.have_key = true;
  m.poses = std::move(poses);
  m.hot_c = st.hotThresholdC;
}

}  // namespace rc::gui

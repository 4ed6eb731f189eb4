#pragma once
// Everything that talks over Ice or runs a deployment command lives here, on worker threads:
// the GUI thread only receives queued signals, so a dead or hanging endpoint never blocks it.
#include <QImage>
#include <QObject>
#include <QPointF>
#include <QStringList>
#include <QVector3D>
#include <QVector>
#include <atomic>
#include <memory>
#include <rc/deploy/controller.hpp>
#include <rc/deploy/deployment.hpp>

#include "views.hpp"

class QTimer;

namespace Ice {
class Communicator;
}

namespace rc {
struct Victim;  // RcFusion.ice
}

namespace rc::gui {

// Every Ice client of the manager (the workers' communicators) comes from here: short timeouts,
// no retries, and an instrumentation observer that counts invocations made on the GUI thread
// (QCoreApplication's thread). That count must stay 0: a call there would freeze the window for
// as long as the component takes to answer or time out. The tests assert it.
std::shared_ptr<Ice::Communicator> makeClientCommunicator();
int remoteCallsOnGuiThread();
QString lastRemoteCallOnGuiThread();  // "operation on proxy" of the last one counted

// A clear, one-line reason for a failed call: typed refusals with their reason
// ("hardware failed: ..."), "not running (connection refused)", "no answer within ...".
QString describeFailure(const std::exception& e);

// Pings every endpoint each period with rc_deploy's Probe (short timeout), one round at a time.
class ProbeWorker : public QObject {
  Q_OBJECT
 public:
  ProbeWorker(QStringList aliases, QStringList endpoints, int timeout_ms, int period_ms);
  ~ProbeWorker() override;
 public slots:
  void begin();  // call in the worker thread
 signals:
  void probed(const QString& alias, bool alive, const QString& why);
  void roundDone();

 private:
  void round();
  QStringList aliases_, endpoints_;
  int timeout_ms_, period_ms_;
  std::unique_ptr<rc::deploy::Probe> probe_;
  QTimer* timer_ = nullptr;
};

// rc_deploy's Controller, driven from one thread so that up()/down() may block freely.
class OpsWorker : public QObject {
  Q_OBJECT
 public:
  OpsWorker(rc::deploy::Deployment d, rc::deploy::Options o);
  ~OpsWorker() override;
  // Thread-safe: a pending up() returns within its 0.1 s poll (the window is closing).
  void interrupt() { interrupted_ = true; }
 public slots:
  void up(const QStringList& aliases);
  void down(const QStringList& aliases);
  void restart(const QStringList& aliases);
 signals:
  void message(const QString& line, bool error);
  void busyChanged(bool busy);

 private:
  std::atomic<bool> interrupted_{false};
  std::unique_ptr<rc::deploy::Controller> c_;
};

struct CbParam {
  QString name, value, type;
  bool editable = false;
};

// RoboCompCommonBehavior::CommonBehavior of one component: period and parameters.
class CommonBehaviorWorker : public QObject {
  Q_OBJECT
 public:
  CommonBehaviorWorker();
  ~CommonBehaviorWorker() override;
  void interrupt();  // thread-safe: destroys the communicator, so a pending call fails at once
 public slots:
  void fetch(const QString& alias, const QString& endpoint);
  void setPeriod(const QString& alias, const QString& endpoint, int period_ms);
  void setParameters(const QString& alias, const QString& endpoint, const QVector<rc::gui::CbParam>& params);
 signals:
  void fetched(const QString& alias, bool ok, int period_ms, const QVector<rc::gui::CbParam>& params,
               const QString& error);
  // The outcome of a user's action (setPeriod, setParameterList), for the messages pane.
  void notice(const QString& line, bool error);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One polled sensor client (laser3dext, cameraext, thermalcamera, differentialrobot).
class SensorWorker : public QObject {
  Q_OBJECT
 public:
  enum class Kind { Laser, Camera, Thermal, Odometry };
  SensorWorker(Kind kind, QString proxy, int period_ms);
  ~SensorWorker() override;
  void interrupt();  // thread-safe: destroys the communicator, so a pending call fails at once
 public slots:
  void begin();
  void startSweep(float min_rad, float max_rad, float speed_rad_s);  // laser only
 signals:
  void connection(bool connected, const QString& why);
  // Laser: the last line of the last sweep (beam angle, range m), and the sweep's points (m, head frame).
  void laserLine(const QVector<QPointF>& angle_range);
  void cloud(const QVector<QVector3D>& points_m);
  void rgbFrame(const QImage& image);
  void thermalFrame(int width, int height, const QVector<float>& temperature_c);
  void odometry(double x_m, double y_m, double yaw_rad);
  // The outcome of a user's action (the laser sweep), for the messages pane.
  void notice(const QString& line, bool error);

 private:
  void poll();
  Kind kind_;
  QString proxy_;
  int period_ms_;
  QTimer* timer_ = nullptr;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One of fusion's victims (rc.Fusion getVictimsPlaced or getVictims) as the map's list shows it:
// the body centre, its box, oriented extent, posture, temperatures, confidence, sweeps and hot
// points (docs/victims.md, victims.json).
VictimRow victimRow(const rc::Victim& v);

// The map dock's victims, from the same data as the demo's victims.json (docs/victims.md,
// "Placement in the map"): each period the mapper's poses of every mapped sweep
// (Mapper.getSweepPoses, a few hundred bytes a sweep), and when they changed (a sweep mapped, the
// pose graph moved) or fusion's hot threshold did, fusion's getVictimsPlaced(poses): the victims in
// the map frame. That call re-runs the tracker over every kept sweep's evidence, so its cost grows
// with the run: a call is made no sooner than placed_cost_factor times the last one's duration after
// it ended (the manager keeps fusion's CPU busy at most 1 / (1 + factor) of the time), and its
// invocation timeout is placed_timeout_ms. Without a mapper proxy, with the mapper unreachable or
// before it has mapped a sweep: fusion's live getVictims (odometry frame), labelled "odometry frame
// (mapper unavailable)" with the reason. getVictimsPlaced refusing (InvalidArgument, NotAvailable),
// timing out, or fusion unreachable: the last good list stays, with the error shown.
class VictimWorker : public QObject {
  Q_OBJECT
 public:
  static constexpr double kPlacedCostFactor = 4;
  static constexpr int kPlacedTimeoutMs = 120000;
  VictimWorker(QString mapper, QString fusion, int period_ms, double placed_cost_factor = kPlacedCostFactor,
               int placed_timeout_ms = kPlacedTimeoutMs);
  ~VictimWorker() override;
  void interrupt();  // thread-safe: destroys the communicator, so a pending call fails at once
 public slots:
  void begin();
 signals:
  void victims(const QVector<rc::gui::VictimRow>& rows);  // a new list (each placement; each poll without a mapper)
  void source(const rc::gui::VictimSource& s);            // what the list is; after victims() when both change
  // Each getVictimsPlaced that answered: the poses given, the sweeps fusion had fused (its cost
  // grows with the evidence it keeps, one per fused sweep), the victims and the call's wall time.
  void placed(int poses, int sweeps_fused, int victims, double seconds);

 private:
  void poll();
  QString mapper_, fusion_;
  int period_ms_;
  double cost_factor_;
  int placed_timeout_ms_;
  QTimer* timer_ = nullptr;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The desktop side for the 3D view: the mapper's map and poses (or, without a mapper, fusion's last
// sweep) and the novelty detector's last report (the victims: VictimWorker). Any may be absent.
class MapWorker : public QObject {
  Q_OBJECT
 public:
  MapWorker(QString mapper, QString fusion, QString novelty, int period_ms);
  ~MapWorker() override;
  void interrupt();  // thread-safe: destroys the communicator, so a pending call fails at once
 public slots:
  void begin();
 signals:
  void connection(bool connected, const QString& why);
  void map(const QVector<QVector3D>& xyz_m, const QVector<QRgb>& rgb, const QVector<float>& temperature_c, float hot_c);
  void markers(const QVector<rc::gui::MapMarker>& markers);  // the novelties
  void path(const QVector<QVector3D>& path_m);

 private:
  void poll();
  QString mapper_, fusion_, novelty_;
  int period_ms_;
  QTimer* timer_ = nullptr;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rc::gui

Q_DECLARE_METATYPE(rc::gui::CbParam)
Q_DECLARE_METATYPE(rc::gui::MapMarker)
Q_DECLARE_METATYPE(rc::gui::VictimRow)
Q_DECLARE_METATYPE(rc::gui::VictimSource)

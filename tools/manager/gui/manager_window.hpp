#pragma once
// The managerComp-like main window: the deployment's graph, start/stop/restart through rc_deploy's
// Controller, per-component logs, config files and CommonBehavior, and live sensor docks.
#include <QMainWindow>
#include <QMap>
#include <QThread>
#include <rc/deploy/deployment.hpp>
#include <vector>

#include "views.hpp"
#include "workers.hpp"

class QLabel;
class QPlainTextEdit;
class QSpinBox;
class QTableWidget;
class QTabWidget;

namespace rc::gui {

struct ManagerConfig {
  QString deployment_file;  // RoboComp rcmanager XML
  QString out_dir;          // logs/ and run/; "" = $RC_ROOT/out
  QString laser = "laser3dext:tcp -h 127.0.0.1 -p 10004";
  QString camera = "cameraext:tcp -h 127.0.0.1 -p 10006";
  QString thermal = "thermalcamera:tcp -h 127.0.0.1 -p 10007";
  QString odometry = "differentialrobot:tcp -h 127.0.0.1 -p 10008";
  QString fusion = "fusion:tcp -h 127.0.0.1 -p 10010";
  QString mapper = "mapper:tcp -h 127.0.0.1 -p 10020";
  QString novelty = "novelty:tcp -h 127.0.0.1 -p 10030";
  int probe_timeout_ms = 300;  // one ice_ping
  int probe_period_ms = 500;
  int sensor_period_ms = 500;
  double start_timeout_s = 20;
  // The victims list: a getVictimsPlaced no sooner than this many times the last one's duration
  // after it (VictimWorker).
  double placed_cost_factor = VictimWorker::kPlacedCostFactor;  // Start: a component that has not answered by then did not come up
};

class ManagerWindow : public QMainWindow {
  Q_OBJECT
 public:
  // Throws rc::deploy::DeployError if the file cannot be read or is not valid.
  explicit ManagerWindow(ManagerConfig config, QWidget* parent = nullptr);
  ~ManagerWindow() override;

  // The last probe's answer (false before the first).
  bool isAlive(const QString& alias) const { return alive_.value(alias, false); }
  QString lastProbeError(const QString& alias) const { return why_.value(alias); }
  int probeRounds() const { return probe_rounds_; }
  QString commonBehaviorStatus() const;
  bool busy() const { return busy_; }
  QString messages() const;  // what the controller reported, one line each
  QStringList aliases() const;

  GraphView* graph() const { return graph_; }
  PolarView* laserView() const { return laser_; }
  ImageView* rgbView() const { return rgb_; }
  ThermalView* thermalView() const { return thermal_; }
  CloudView* cloudView() const { return cloud_; }
  PathView* pathView() const { return path_; }
  MapView* mapView() const { return map_; }
  VictimList* victimList() const { return victims_; }
  QPlainTextEdit* configEditor() const { return config_edit_; }

 public slots:
  void start(const QStringList& aliases = {});    // and what they depend on; all if empty
  void stop(const QStringList& aliases = {});     // all if empty
  void restart(const QStringList& aliases = {});  // all if empty
  void select(const QString& alias);
  void saveConfig();
  void refreshCommonBehavior();
  void setPeriod(int period_ms);  // of the selected component, through CommonBehavior
  void applyParameters();         // the parameter table, through CommonBehavior::setParameterList
  void startLaserSweep();

 signals:
  void opUp(const QStringList&);
  void opDown(const QStringList&);
  void opRestart(const QStringList&);
  void cbFetch(const QString& alias, const QString& endpoint);
  void cbSetPeriod(const QString& alias, const QString& endpoint, int period_ms);
  void cbSetParameters(const QString& alias, const QString& endpoint, const QVector<rc::gui::CbParam>&);
  void laserSweep(float min_rad, float max_rad, float speed_rad_s);

 private:
  void adopt(QObject* worker, const QString& name);  // moves it to a new thread of its own
  void buildGraph();
  void buildNodePanel();
  void buildDocks();
  void refreshLogs();
  void showVictimMarkers();
  void say(const QString& line, bool error);  // one line in the Control tab's messages
  void queueNotice(const char* what, const QStringList& aliases);
  void onFetched(const QString& alias, bool ok, int period, const QVector<CbParam>& params, const QString& error);
  const rc::deploy::Component* selectedComponent() const;

  ManagerConfig cfg_;
  rc::deploy::Deployment d_;
  rc::deploy::Paths paths_;
  QString out_dir_;
  std::vector<QThread*> threads_;
  OpsWorker* ops_ = nullptr;  // owned by their threads (deleted when those end)
  CommonBehaviorWorker* cb_worker_ = nullptr;
  std::vector<SensorWorker*> sensor_workers_;
  MapWorker* map_worker_ = nullptr;
  VictimWorker* victim_worker_ = nullptr;
  QVector<VictimRow> victim_rows_;  // what the list shows (the map's victim boxes)
  QMap<QString, bool> alive_;
  QMap<QString, QString> why_;
  int probe_rounds_ = 0;
  bool busy_ = false;
  QString selected_;
  QString params_alias_;  // whose parameters the CommonBehavior table shows ("" = none)

  GraphView* graph_ = nullptr;
  QLabel* node_title_ = nullptr;
  QTabWidget* tabs_ = nullptr;
  QTabWidget* log_tabs_ = nullptr;
  QMap<QString, QPlainTextEdit*> logs_;
  QMap<QString, long long> log_sizes_;
  QPlainTextEdit* messages_ = nullptr;
  QPlainTextEdit* config_edit_ = nullptr;
  QLabel* config_path_ = nullptr;
  QSpinBox* period_ = nullptr;
  QTableWidget* params_ = nullptr;
  QLabel* cb_status_ = nullptr;
  PolarView* laser_ = nullptr;
  ImageView* rgb_ = nullptr;
  ThermalView* thermal_ = nullptr;
  CloudView* cloud_ = nullptr;
  PathView* path_ = nullptr;
  MapView* map_ = nullptr;
  VictimList* victims_ = nullptr;
};

}  // namespace rc::gui

#include "manager_window.hpp"

#include <QAction>
#include <QComboBox>
#include <QDockWidget>
#include <QFile>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMenu>
#include <QMessageBox>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QScrollBar>
#include <QSpinBox>
#include <QSplitter>
#include <QStatusBar>
#include <QTabWidget>
#include <QTableWidget>
#include <QTimer>
#include <QToolBar>
#include <QVBoxLayout>
#include <cstdio>
#include <rc/deploy/process.hpp>

namespace rc::gui {

ManagerWindow::ManagerWindow(ManagerConfig config, QWidget* parent)
    : QMainWindow(parent), cfg_(std::move(config)), paths_(rc::deploy::Paths::fromEnvironment()) {
  qRegisterMetaType<CbParam>();
  qRegisterMetaType<QVector<CbParam>>();
  qRegisterMetaType<QVector<QPointF>>();
  qRegisterMetaType<QVector<QVector3D>>();
  qRegisterMetaType<QVector<float>>();
  qRegisterMetaType<QVector<QRgb>>("QVector<QRgb>");
  qRegisterMetaType<QVector<MapMarker>>("QVector<rc::gui::MapMarker>");
  qRegisterMetaType<QVector<VictimRow>>("QVector<rc::gui::VictimRow>");
  qRegisterMetaType<VictimSource>("rc::gui::VictimSource");

  d_ = rc::deploy::Deployment::load(cfg_.deployment_file.toStdString());
  d_.validate();
  out_dir_ = cfg_.out_dir.isEmpty() ? QString::fromStdString(paths_.root) + "/out" : cfg_.out_dir;
  setWindowTitle("rc manager - " + QFileInfo(cfg_.deployment_file).fileName());

  graph_ = new GraphView;
  buildGraph();
  buildNodePanel();
  auto* split = new QSplitter(Qt::Vertical);
  split->addWidget(graph_);
  split->addWidget(tabs_);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);
  setCentralWidget(split);
  buildDocks();

  auto* tb = addToolBar("deployment");
  tb->setObjectName("deployment");
  tb->addAction("Start all", this, [this] { start(); });
  tb->addAction("Stop all", this, [this] { stop(); });
  tb->addAction("Restart all", this, [this] { restart(); });
  tb->addSeparator();
  tb->addAction("Laser: sweep", this, &ManagerWindow::startLaserSweep);

  // Deployment commands: one thread, rc_deploy's Controller.
  rc::deploy::Options o;
  o.paths = paths_;
  o.out_dir = out_dir_.toStdString();
  o.start_timeout_s = cfg_.start_timeout_s;
  auto* ops = new OpsWorker(d_, o);
  ops_ = ops;
  adopt(ops, "ops");
  connect(this, &ManagerWindow::opUp, ops, &OpsWorker::up);
  connect(this, &ManagerWindow::opDown, ops, &OpsWorker::down);
  connect(this, &ManagerWindow::opRestart, ops, &OpsWorker::restart);
  connect(ops, &OpsWorker::message, this, &ManagerWindow::say);
  connect(ops, &OpsWorker::busyChanged, this, [this](bool b) {
    busy_ = b;
    statusBar()->showMessage(b ? "working..." : "ready");
  });

  // Liveness: ice_ping every period, on its own thread.
  QStringList aliases, endpoints;
  for (const auto& c : d_.components) {
    aliases << QString::fromStdString(c.alias);
    endpoints << QString::fromStdString(rc::deploy::expand(c.endpoint, paths_));
  }
  auto* probe = new ProbeWorker(aliases, endpoints, cfg_.probe_timeout_ms, cfg_.probe_period_ms);
  adopt(probe, "probe");
  connect(probe, &ProbeWorker::probed, this, [this](const QString& alias, bool ok, const QString& why) {
    alive_[alias] = ok;
    why_[alias] = why;
    graph_->setState(alias, ok);
  });
  connect(probe, &ProbeWorker::roundDone, this, [this] { ++probe_rounds_; });
  QMetaObject::invokeMethod(probe, "begin", Qt::QueuedConnection);

  // CommonBehavior calls.
  auto* cb = new CommonBehaviorWorker;
  cb_worker_ = cb;
  adopt(cb, "commonbehavior");
  connect(cb, &CommonBehaviorWorker::notice, this, &ManagerWindow::say);
  connect(this, &ManagerWindow::cbFetch, cb, &CommonBehaviorWorker::fetch);
  connect(this, &ManagerWindow::cbSetPeriod, cb, &CommonBehaviorWorker::setPeriod);
  connect(this, &ManagerWindow::cbSetParameters, cb, &CommonBehaviorWorker::setParameters);
  connect(cb, &CommonBehaviorWorker::fetched, this, &ManagerWindow::onFetched);

  // Sensors: one client thread each, so one slow component does not hold up the others.
  auto sensor = [this](SensorWorker::Kind k, const QString& proxy, SensorView* view, const char* name) {
    auto* w = new SensorWorker(k, proxy, cfg_.sensor_period_ms);
    sensor_workers_.push_back(w);
    adopt(w, name);
    connect(w, &SensorWorker::notice, this, &ManagerWindow::say);
    connect(w, &SensorWorker::connection, view, &SensorView::setConnection);
    QMetaObject::invokeMethod(w, "begin", Qt::QueuedConnection);
    return w;
  };
  auto* lw = sensor(SensorWorker::Kind::Laser, cfg_.laser, laser_, "laser");
  connect(lw, &SensorWorker::laserLine, laser_, &PolarView::setLine);
  connect(lw, &SensorWorker::connection, cloud_, &SensorView::setConnection);
  connect(lw, &SensorWorker::cloud, cloud_, &CloudView::setPoints);
  connect(this, &ManagerWindow::laserSweep, lw, &SensorWorker::startSweep);
  connect(sensor(SensorWorker::Kind::Camera, cfg_.camera, rgb_, "camera"), &SensorWorker::rgbFrame, rgb_,
          &ImageView::setImage);
  connect(sensor(SensorWorker::Kind::Thermal, cfg_.thermal, thermal_, "thermal"), &SensorWorker::thermalFrame, thermal_,
          &ThermalView::setFrame);
  connect(sensor(SensorWorker::Kind::Odometry, cfg_.odometry, path_, "odometry"), &SensorWorker::odometry, path_,
          &PathView::addPose);

  // The desktop side: fused map, novelties, corrected path.
  auto* mw = new MapWorker(cfg_.mapper, cfg_.fusion, cfg_.novelty, std::max(cfg_.sensor_period_ms, 1000));
  map_worker_ = mw;
  adopt(mw, "map");
  connect(mw, &MapWorker::connection, map_, &SensorView::setConnection);
  connect(mw, &MapWorker::map, map_, &MapView::setMap);
  connect(mw, &MapWorker::markers, map_, &MapView::setMarkers);
  connect(mw, &MapWorker::path, map_, &MapView::setPath);
  QMetaObject::invokeMethod(mw, "begin", Qt::QueuedConnection);
  // The victims, on a thread of their own (a placement can take seconds): the list and the map's
  // boxes, in the map frame (getVictimsPlaced over the mapper's sweep poses) or said otherwise.
  auto* vw = new VictimWorker(cfg_.mapper, cfg_.fusion, std::max(cfg_.sensor_period_ms, 1000), cfg_.placed_cost_factor);
  victim_worker_ = vw;
  adopt(vw, "victims");
  connect(vw, &VictimWorker::victims, this, [this](const QVector<VictimRow>& rows) {
    victim_rows_ = rows;
    victims_->setVictims(rows);
    showVictimMarkers();
  });
  connect(vw, &VictimWorker::source, this, [this](const VictimSource& s) {
    victims_->setSource(s);
    showVictimMarkers();
  });
  connect(vw, &VictimWorker::placed, this, [this](int poses, int fused, int victims, double seconds) {
    // The cost, and where they are (the list's rows arrived just before: the same thread's signals
    // come in order), to compare with victims.json.
    QString where;
    for (const auto& v : victim_rows_)
      where += QString(" %1 (%2, %3, %4)").arg(v.id).arg(v.position.x(), 0, 'f', 3).arg(v.position.y(), 0, 'f', 3).arg(v.position.z(), 0, 'f', 3);
    std::fprintf(stderr, "rc-manager: getVictimsPlaced over %d sweep pose(s), %d sweep(s) fused: %d victim(s) in %.3f s:%s\n",
                 poses, fused, victims, seconds, qPrintable(where));
  });
  QMetaObject::invokeMethod(vw, "begin", Qt::QueuedConnection);

  auto* logs = new QTimer(this);
  connect(logs, &QTimer::timeout, this, &ManagerWindow::refreshLogs);
  logs->start(1000);
  if (!d_.components.empty()) select(QString::fromStdString(d_.components.front().alias));
  statusBar()->showMessage("ready");
  resize(1400, 900);
}

ManagerWindow::~ManagerWindow() {
  // Closing must not wait out a component: a pending Start gives up within its 0.1 s poll, and
  // every client's communicator is destroyed, so calls in flight fail at once (a Stop in progress
  // still finishes: at most its grace period per component).
  ops_->interrupt();
  cb_worker_->interrupt();
  for (auto* w : sensor_workers_) w->interrupt();
  map_worker_->interrupt();
  victim_worker_->interrupt();
  for (auto* t : threads_) t->quit();
  for (auto* t : threads_) t->wait();
}

void ManagerWindow::showVictimMarkers() {
  const VictimSource& s = victims_->source();
  QVector<MapMarker> m;
  for (const auto& v : victim_rows_)
    m.push_back({v.position, v.box, QString::fromUtf8("victim %1  %2 °C").arg(v.id).arg(v.peak_c, 0, 'f', 1),
                 MapMarker::Kind::Victim});
  map_->setVictimMarkers(m, s.frame == VictimSource::Frame::Map        ? QString("map frame")
                            : s.frame == VictimSource::Frame::Odometry ? QString("odometry frame (mapper unavailable)")
                                                                       : QString());
}

void ManagerWindow::say(const QString& line, bool error) { messages_->appendPlainText(error ? "! " + line : line); }

void ManagerWindow::queueNotice(const char* what, const QStringList& aliases) {
  // Operations run one after the other on the ops thread: say so when one has to wait.
  if (busy_)
    say(QString("%1 %2: queued behind the operation in progress").arg(what, aliases.isEmpty() ? "all" : aliases.join(", ")),
        false);
}

void ManagerWindow::adopt(QObject* worker, const QString& name) {
  auto* t = new QThread(this);
  worker->moveToThread(t);
  // Deleted in its own thread once the thread's loop ends (the destructor quits and waits).
  connect(t, &QThread::finished, worker, &QObject::deleteLater);
  t->setObjectName(name);
  threads_.push_back(t);
  t->start();
}

QStringList ManagerWindow::aliases() const {
  QStringList l;
  for (const auto& c : d_.components) l << QString::fromStdString(c.alias);
  return l;
}

void ManagerWindow::buildGraph() {
  QVector<GraphNode> nodes;
  for (const auto& c : d_.components) {
    GraphNode n;
    n.alias = QString::fromStdString(c.alias);
    n.pos = QPointF(c.x, c.y);
    n.radius = c.radius;
    for (const auto& d : c.dependencies) n.dependencies << QString::fromStdString(d);
    nodes.push_back(n);
  }
  graph_->setNodes(nodes);
  connect(graph_, &GraphView::nodeSelected, this, &ManagerWindow::select);
  connect(graph_, &GraphView::nodeMenu, this, [this](const QString& alias, const QPoint& at) {
    QMenu m;
    m.addAction("Start " + alias, [this, alias] { start({alias}); });
    m.addAction("Stop " + alias, [this, alias] { stop({alias}); });
    m.addAction("Restart " + alias, [this, alias] { restart({alias}); });
    m.exec(at);
  });
}

void ManagerWindow::buildNodePanel() {
  tabs_ = new QTabWidget;

  // Selected component: buttons and the controller's messages.
  auto* ctl = new QWidget;
  auto* cl = new QVBoxLayout(ctl);
  node_title_ = new QLabel;
  auto* row = new QHBoxLayout;
  for (auto [label, fn] :
       {std::pair<const char*, void (ManagerWindow::*)(const QStringList&)>{"Start", &ManagerWindow::start},
        {"Stop", &ManagerWindow::stop},
        {"Restart", &ManagerWindow::restart}}) {
    auto* b = new QPushButton(label);
    connect(b, &QPushButton::clicked, this, [this, fn = fn] {
      if (!selected_.isEmpty()) (this->*fn)({selected_});
    });
    row->addWidget(b);
  }
  row->addStretch();
  cl->addWidget(node_title_);
  cl->addLayout(row);
  messages_ = new QPlainTextEdit;
  messages_->setReadOnly(true);
  messages_->setMaximumBlockCount(2000);
  cl->addWidget(messages_);
  tabs_->addTab(ctl, "Control");

  // One log pane per component.
  log_tabs_ = new QTabWidget;
  for (const auto& c : d_.components) {
    auto* e = new QPlainTextEdit;
    e->setReadOnly(true);
    e->setLineWrapMode(QPlainTextEdit::NoWrap);
    e->setFont(QFont("monospace", 9));
    logs_[QString::fromStdString(c.alias)] = e;
    log_tabs_->addTab(e, QString::fromStdString(c.alias));
  }
  tabs_->addTab(log_tabs_, "Logs");

  // The config file, editable.
  auto* cfg = new QWidget;
  auto* fl = new QVBoxLayout(cfg);
  config_path_ = new QLabel;
  config_edit_ = new QPlainTextEdit;
  config_edit_->setFont(QFont("monospace", 9));
  auto* save = new QPushButton("Save");
  connect(save, &QPushButton::clicked, this, &ManagerWindow::saveConfig);
  fl->addWidget(config_path_);
  fl->addWidget(config_edit_);
  fl->addWidget(save, 0, Qt::AlignRight);
  tabs_->addTab(cfg, "Config");

  // CommonBehavior: period and parameters.
  auto* cbw = new QWidget;
  auto* bl = new QVBoxLayout(cbw);
  auto* pr = new QHBoxLayout;
  period_ = new QSpinBox;
  period_->setRange(1, 100000);
  period_->setSuffix(" ms");
  auto* setp = new QPushButton("Set period");
  auto* refresh = new QPushButton("Refresh");
  auto* apply = new QPushButton("Apply parameters");
  pr->addWidget(new QLabel("Period"));
  pr->addWidget(period_);
  pr->addWidget(setp);
  pr->addStretch();
  pr->addWidget(refresh);
  pr->addWidget(apply);
  cb_status_ = new QLabel;
  params_ = new QTableWidget(0, 3);
  params_->setHorizontalHeaderLabels({"parameter", "value", "type"});
  params_->horizontalHeader()->setStretchLastSection(true);
  bl->addLayout(pr);
  bl->addWidget(cb_status_);
  bl->addWidget(params_);
  tabs_->addTab(cbw, "CommonBehavior");
  connect(refresh, &QPushButton::clicked, this, &ManagerWindow::refreshCommonBehavior);
  connect(setp, &QPushButton::clicked, this, [this] { setPeriod(period_->value()); });
  connect(apply, &QPushButton::clicked, this, &ManagerWindow::applyParameters);
}

void ManagerWindow::buildDocks() {
  laser_ = new PolarView("laser: current line");
  rgb_ = new ImageView("RGB camera");
  thermal_ = new ThermalView("thermal camera");
  cloud_ = new CloudView("3D: last sweep (drag to orbit)");
  path_ = new PathView("odometry path");
  map_ = new MapView("fused map (drag to orbit)");
  // The map dock: a colour-mode selector above the view.
  auto* map_panel = new QWidget;
  auto* map_layout = new QVBoxLayout(map_panel);
  map_layout->setContentsMargins(0, 0, 0, 0);
  auto* mode = new QComboBox;
  mode->setObjectName("mapMode");
  for (auto m : {MapView::Mode::Height, MapView::Mode::Rgb, MapView::Mode::Temperature, MapView::Mode::Binarised})
    mode->addItem("colour: " + MapView::modeName(m), int(m));
  connect(mode, qOverload<int>(&QComboBox::currentIndexChanged), map_,
          [this, mode](int) { map_->setMode(MapView::Mode(mode->currentData().toInt())); });
  map_layout->addWidget(mode);
  // Fusion's victims listed under the map (the fields of docs/victims.md's victims.json), below a
  // splitter that gives the map most of the dock.
  victims_ = new VictimList;
  victims_->setObjectName("victimList");
  auto* map_split = new QSplitter(Qt::Vertical);
  map_split->setObjectName("mapSplit");
  map_split->addWidget(map_);
  map_split->addWidget(victims_);
  map_split->setStretchFactor(0, 3);
  map_split->setStretchFactor(1, 1);
  map_layout->addWidget(map_split, 1);
  QDockWidget* prev = nullptr;
  auto dock = [&](QWidget* w, const QString& title, Qt::DockWidgetArea area) {
    auto* d = new QDockWidget(title, this);
    d->setObjectName(title);
    d->setWidget(w);
    addDockWidget(area, d);
    prev = d;
  };
  dock(laser_, "Laser", Qt::RightDockWidgetArea);
  QDockWidget* first = prev;
  dock(cloud_, "3D view", Qt::RightDockWidgetArea);
  dock(path_, "Odometry", Qt::RightDockWidgetArea);
  QDockWidget* path = prev;
  dock(rgb_, "RGB", Qt::RightDockWidgetArea);
  QDockWidget* rgb = prev;
  dock(thermal_, "Thermal", Qt::RightDockWidgetArea);
  splitDockWidget(first, rgb, Qt::Horizontal);
  tabifyDockWidget(rgb, prev);
  tabifyDockWidget(path, findChild<QDockWidget*>("3D view"));
  dock(map_panel, "Fused map", Qt::RightDockWidgetArea);
  tabifyDockWidget(path, prev);
  prev->raise();
}

QString ManagerWindow::commonBehaviorStatus() const { return cb_status_->text(); }

const rc::deploy::Component* ManagerWindow::selectedComponent() const { return d_.find(selected_.toStdString()); }

void ManagerWindow::start(const QStringList& aliases) {
  queueNotice("start", aliases);
  emit opUp(aliases);
}

QString ManagerWindow::messages() const { return messages_->toPlainText(); }
void ManagerWindow::stop(const QStringList& aliases) {
  queueNotice("stop", aliases);
  emit opDown(aliases);
}
void ManagerWindow::restart(const QStringList& aliases) {
  queueNotice("restart", aliases);
  emit opRestart(aliases);
}
void ManagerWindow::startLaserSweep() { emit laserSweep(-0.6f, 0.6f, 0.6f); }

void ManagerWindow::select(const QString& alias) {
  const auto* c = d_.find(alias.toStdString());
  if (!c) {
    say("no component '" + alias + "' in " + cfg_.deployment_file, true);
    return;
  }
  selected_ = alias;
  graph_->setSelected(alias);
  node_title_->setText(QString("<b>%1</b> &nbsp; %2").arg(alias, QString::fromStdString(c->endpoint).toHtmlEscaped()));
  if (auto* e = logs_.value(alias)) log_tabs_->setCurrentWidget(e);
  const QString path =
      c->config_file.empty() ? QString() : QString::fromStdString(rc::deploy::resolvePath(c->config_file, paths_));
  config_path_->setText(path.isEmpty() ? "(no config file)" : path);
  QFile f(path);
  config_edit_->setPlainText(!path.isEmpty() && f.open(QIODevice::ReadOnly) ? QString::fromUtf8(f.readAll()) : "");
  config_edit_->document()->setModified(false);
  params_->setRowCount(0);  // the table is the selected component's only
  params_alias_.clear();
  refreshCommonBehavior();
}

void ManagerWindow::saveConfig() {
  const auto* c = selectedComponent();
  if (!c) {
    say("save: no component selected", true);
    return;
  }
  if (c->config_file.empty()) {
    say("save refused: " + selected_ + " has no configFile in the deployment", true);
    return;
  }
  const QString path = QString::fromStdString(rc::deploy::resolvePath(c->config_file, paths_));
  QString text = config_edit_->toPlainText();
  if (!text.isEmpty() && !text.endsWith('\n')) text += '\n';  // property files are read line by line
  QFile f(path);
  if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate) || f.write(text.toUtf8()) < 0) {
    say("save refused: cannot write " + path + ": " + f.errorString(), true);
    return;
  }
  config_edit_->document()->setModified(false);
  say("saved " + path + " (restart " + selected_ + " to apply)", false);
}

void ManagerWindow::refreshCommonBehavior() {
  const auto* c = selectedComponent();
  if (!c) return;
  cb_status_->setText("asking " + QString::fromStdString(c->endpoint) + " ...");
  emit cbFetch(selected_, QString::fromStdString(rc::deploy::expand(c->endpoint, paths_)));
}

void ManagerWindow::applyParameters() {
  auto* c = selectedComponent();
  if (!c) {
    say("apply parameters: no component selected", true);
    return;
  }
  if (params_alias_ != selected_) {
    say("apply parameters refused: no parameters of " + selected_ + " fetched yet (Refresh once it answers)", true);
    return;
  }
  // Only the editable ones: the others are read-only in the component, which refuses them.
  QVector<CbParam> ps;
  for (int r = 0; r < params_->rowCount(); ++r) {
    if (!params_->item(r, 0) || !params_->item(r, 1) || !params_->item(r, 2)) continue;
    if (!(params_->item(r, 1)->flags() & Qt::ItemIsEditable)) continue;
    CbParam p;
    p.name = params_->item(r, 0)->text();
    p.value = params_->item(r, 1)->text();
    p.type = params_->item(r, 2)->text();
    p.editable = true;
    ps.push_back(p);
  }
  if (ps.isEmpty()) {
    say("apply parameters: " + selected_ + " has no editable parameters", true);
    return;
  }
  emit cbSetParameters(selected_, QString::fromStdString(rc::deploy::expand(c->endpoint, paths_)), ps);
}

void ManagerWindow::setPeriod(int period_ms) {
  if (auto* c = selectedComponent())
    emit cbSetPeriod(selected_, QString::fromStdString(rc::deploy::expand(c->endpoint, paths_)), period_ms);
  else
    say("set period: no component selected", true);
}

void ManagerWindow::onFetched(const QString& alias, bool ok, int period, const QVector<CbParam>& params,
                              const QString& error) {
  if (alias != selected_) return;
  if (!ok) {
    cb_status_->setText("not connected: " + error);
    return;
  }
  cb_status_->setText(QString("%1: period %2 ms, %3 parameters").arg(alias).arg(period).arg(params.size()));
  params_alias_ = alias;
  period_->setValue(period);
  params_->setRowCount(params.size());
  for (int r = 0; r < params.size(); ++r) {
    auto item = [](const QString& s, bool editable) {
      auto* i = new QTableWidgetItem(s);
      i->setFlags(editable ? i->flags() | Qt::ItemIsEditable : i->flags() & ~Qt::ItemIsEditable);
      return i;
    };
    params_->setItem(r, 0, item(params[r].name, false));
    params_->setItem(r, 1, item(params[r].value, params[r].editable));
    params_->setItem(r, 2, item(params[r].type, false));
  }
}

void ManagerWindow::refreshLogs() {
  const rc::deploy::RunDir run(out_dir_.toStdString());
  for (auto it = logs_.begin(); it != logs_.end(); ++it) {
    const std::string path = run.logPath(it.key().toStdString());
    const long long size = rc::deploy::fileSize(path);
    if (log_sizes_.value(it.key(), -1) == size) continue;
    log_sizes_[it.key()] = size;
    QString text;
    for (const auto& l : rc::deploy::tailLines(path, 300)) text += QString::fromStdString(l) + '\n';
    it.value()->setPlainText(text);
    it.value()->verticalScrollBar()->setValue(it.value()->verticalScrollBar()->maximum());
  }
}

}  // namespace rc::gui

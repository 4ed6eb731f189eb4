// rc-manager [FILE]: the managerComp-like GUI (tools/rc manager). Proxies for the live views come
// from --settings FILE (an ini file, [proxies] laser= camera= thermal= odometry= fusion= mapper=
// novelty=) and the options
// below, which win over it; the defaults are the ports of etc/*.conf.
#include <QApplication>
#include <QCommandLineParser>
#include <QMessageBox>
#include <QSettings>
#include <cstdio>

#include "manager_window.hpp"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("rc-manager");
  rc::gui::ManagerConfig cfg;
  const auto paths = rc::deploy::Paths::fromEnvironment();

  QCommandLineParser p;
  p.setApplicationDescription(
      "Starts, watches and stops a deployment (RoboComp rcmanager XML), with live sensor views.");
  p.addHelpOption();
  p.addPositionalArgument("FILE", "deployment file (default etc/deploy/simulated.xml)", "[FILE]");
  QCommandLineOption out("out", "where logs/ and run/ go (default $RC_ROOT/out)", "DIR");
  QCommandLineOption settings("settings", "ini file with [proxies] laser, camera, thermal, odometry, fusion, mapper, novelty", "FILE");
  QCommandLineOption laser("laser", "rc::Laser3DExt proxy", "PROXY");
  QCommandLineOption camera("camera", "rc::CameraExt proxy", "PROXY");
  QCommandLineOption thermal("thermal", "rc::ThermalCamera proxy", "PROXY");
  QCommandLineOption odometry("odometry", "RoboCompDifferentialRobot proxy", "PROXY");
  QCommandLineOption fusion("fusion", "rc::Fusion proxy", "PROXY");
  QCommandLineOption mapper("mapper", "rc::Mapper proxy", "PROXY");
  QCommandLineOption novelty("novelty", "rc::NoveltyDetector proxy", "PROXY");
  QCommandLineOption timeout("probe-timeout", "ice_ping timeout in ms (default 300)", "MS");
  p.addOptions({out, settings, laser, camera, thermal, odometry, fusion, mapper, novelty, timeout});
  p.process(app);

  const QStringList args = p.positionalArguments();
  cfg.deployment_file = args.isEmpty() ? QString::fromStdString(paths.root) + "/etc/deploy/simulated.xml" : args[0];
  cfg.out_dir = p.value(out);
  if (p.isSet(settings)) {
    QSettings s(p.value(settings), QSettings::IniFormat);
    cfg.laser = s.value("proxies/laser", cfg.laser).toString();
    cfg.camera = s.value("proxies/camera", cfg.camera).toString();
    cfg.thermal = s.value("proxies/thermal", cfg.thermal).toString();
    cfg.odometry = s.value("proxies/odometry", cfg.odometry).toString();
    cfg.fusion = s.value("proxies/fusion", cfg.fusion).toString();
    cfg.mapper = s.value("proxies/mapper", cfg.mapper).toString();
    cfg.novelty = s.value("proxies/novelty", cfg.novelty).toString();
  }
  if (p.isSet(laser)) cfg.laser = p.value(laser);
  if (p.isSet(camera)) cfg.camera = p.value(camera);
  if (p.isSet(thermal)) cfg.thermal = p.value(thermal);
  if (p.isSet(odometry)) cfg.odometry = p.value(odometry);
  if (p.isSet(fusion)) cfg.fusion = p.value(fusion);
  if (p.isSet(mapper)) cfg.mapper = p.value(mapper);
  if (p.isSet(novelty)) cfg.novelty = p.value(novelty);
  if (p.isSet(timeout)) cfg.probe_timeout_ms = p.value(timeout).toInt();

  try {
    rc::gui::ManagerWindow w(cfg);
    w.show();
    return app.exec();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-manager: %s\n", e.what());
    return 2;
  }
}

#pragma once
// The manager's drawings: the component graph and the live sensor views. Plain QPainter widgets;
// they only hold the last data they were given and never call out.
#include <QImage>
#include <QMap>
#include <QPointF>
#include <QVector3D>
#include <QVector>
#include <QWidget>
#include <cmath>

class QLabel;
class QTableWidget;

namespace rc::gui {

struct GraphNode {
  QString alias;
  QPointF pos;  // scene units, as in the deployment file
  double radius = 10;
  QStringList dependencies;
  enum class State { Unknown, Alive, Dead } state = State::Unknown;
};

class GraphView : public QWidget {
  Q_OBJECT
 public:
  explicit GraphView(QWidget* parent = nullptr);
  void setNodes(QVector<GraphNode> nodes);
  void setState(const QString& alias, bool alive);
  void setSelected(const QString& alias);
  QString selected() const { return selected_; }
  QSize sizeHint() const override { return {500, 400}; }
 signals:
  void nodeSelected(const QString& alias);
  void nodeMenu(const QString& alias, const QPoint& global_pos);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent*) override;

 private:
  QPointF toWidget(QPointF scene) const;
  int hit(QPointF widget_pos) const;
  QVector<GraphNode> nodes_;
  QString selected_;
};

// A view that shows "not connected" (and why) until its client reaches the component.
class SensorView : public QWidget {
  Q_OBJECT
 public:
  explicit SensorView(QString title, QWidget* parent = nullptr);
  bool connected() const { return connected_; }
  bool hasData() const { return has_data_; }
  QString why() const { return why_; }       // what the view says besides its data ("" = nothing)
  int updates() const { return updates_; }   // data handed to the view so far
  QSize sizeHint() const override { return {360, 280}; }
 public slots:
  void setConnection(bool connected, const QString& why);

 protected:
  void paintEvent(QPaintEvent*) override;
  virtual void paintData(QPainter& p) = 0;
  bool has_data_ = false;
  int updates_ = 0;

 private:
  QString title_, why_ = "connecting...";
  bool connected_ = false;
};

class PolarView : public SensorView {
  Q_OBJECT
 public:
  using SensorView::SensorView;
 public slots:
  void setLine(const QVector<QPointF>& angle_range);

 protected:
  void paintData(QPainter& p) override;

 private:
  QVector<QPointF> line_;
};

class ImageView : public SensorView {
  Q_OBJECT
 public:
  using SensorView::SensorView;
 public slots:
  void setImage(const QImage& image);

 protected:
  void paintData(QPainter& p) override;

 private:
  QImage image_;
};

// Temperatures (°C) through an "iron" colour map, with a legend of the range shown.
class ThermalView : public SensorView {
  Q_OBJECT
 public:
  using SensorView::SensorView;
  static QRgb colour(double t01);  // t01 in [0, 1]
 public slots:
  void setFrame(int width, int height, const QVector<float>& temperature_c);

 protected:
  void paintData(QPainter& p) override;

 private:
  QImage image_;
  float min_c_ = 0, max_c_ = 0;
};

// A 3D view the mouse orbits (drag) and zooms (wheel): the camera state both 3D views share.
class OrbitView : public SensorView {
  Q_OBJECT
 public:
  using SensorView::SensorView;

 protected:
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;
  double yaw_ = -0.6, pitch_ = 0.5, scale_ = 1.0;
  QPoint last_;
};

// Software-projected points, coloured by height; drag to orbit, wheel to zoom.
class CloudView : public OrbitView {
  Q_OBJECT
 public:
  using OrbitView::OrbitView;
  int points() const { return points_.size(); }
 public slots:
  void setPoints(const QVector<QVector3D>& points_m);

 protected:
  void paintData(QPainter& p) override;

 private:
  QVector<QVector3D> points_;
  float zmin_ = 0, zmax_ = 1;
  QVector3D centre_;
};

// The fused map in 3D: colour by height, RGB, temperature or hot/cold (binarised), with the
// victims and novelties drawn as labelled boxes and the robot's path; drag to orbit, wheel to zoom.
// Rendered into an image with a depth buffer, so 10^6 points stay interactive.
struct MapMarker {
  QVector3D centre, size;  // world frame, m (axis-aligned box)
  QString label;
  enum class Kind { Victim, Appeared, Disappeared } kind = Kind::Victim;
};

class MapView : public OrbitView {
  Q_OBJECT
 public:
  enum class Mode { Height, Rgb, Temperature, Binarised };
  using OrbitView::OrbitView;
  int points() const { return xyz_.size(); }
  Mode mode() const { return mode_; }
  int markers() const { return markers_.size() + victim_markers_.size(); }
  int victimMarkers() const { return victim_markers_.size(); }
  // The colour a point gets in the current mode (for tests and the legend).
  QRgb colourOf(int i) const;
  static QString modeName(Mode m);
 public slots:
  // rgb may be empty; temperature NaN where unobserved; hot_c NaN = none.
  void setMap(const QVector<QVector3D>& xyz_m, const QVector<QRgb>& rgb, const QVector<float>& temperature_c,
              float hot_c);
  void setMarkers(const QVector<rc::gui::MapMarker>& markers);  // novelties (and anything else)
  // The victims' boxes, apart from the other markers (VictimWorker's list); frame: what their
  // positions are in ("map frame", "odometry frame"), shown in the legend.
  void setVictimMarkers(const QVector<rc::gui::MapMarker>& markers, const QString& frame);
  void setPath(const QVector<QVector3D>& path_m);
  void setMode(rc::gui::MapView::Mode m);

 protected:
  void paintData(QPainter& p) override;

 private:
  QPointF project(const QVector3D& q, double* depth = nullptr) const;
  QVector<QVector3D> xyz_, path_;
  QVector<QRgb> rgb_;
  QVector<float> temp_;
  QVector<MapMarker> markers_, victim_markers_;
  QString victim_frame_;
  float hot_c_ = NAN, tmin_ = 0, tmax_ = 1, zmin_ = 0, zmax_ = 1;
  Mode mode_ = Mode::Height;
  QVector3D centre_;
};

// One victim as the manager lists it: the fields of docs/victims.md's victims.json, from fusion's
// getVictimsPlaced (map frame) or, without the mapper, getVictims (odometry frame) (rc::Victim;
// victimRow in workers.hpp converts).
struct VictimRow {
  int id = 0;
  QVector3D position, extent;  // body centre and oriented extent (length, width, height), m
  QVector3D box;               // axis-aligned body box size (victims.json extent_m), m: the map's marker
  QString posture;
  float peak_c = NAN, mean_c = NAN;
  float confidence = NAN;      // [0, 1]
  int sweeps = 0, points = 0;  // sweeps that saw it, hot points
};

// Where the listed victims come from (VictimWorker), shown above the list: the frame of their
// positions and, when the last refresh failed, why (the rows are then the last good ones).
struct VictimSource {
  enum class Frame { None, Map, Odometry } frame = Frame::None;
  QString text = "victims: connecting...";  // e.g. "map frame: ..." or "odometry frame (mapper unavailable): ..."
  QString error;                             // "" = the last refresh gave the rows shown
  int poses = 0;                             // Map: the sweep poses they were placed by
  int sweeps_fused = 0;                      // Map: fusion's fused sweeps then (its kept evidence)
  double seconds = NAN;                      // Map: how long getVictimsPlaced took
};

// The victims under the map view: a line saying which frame they are in (and any error), then a
// row each, in id order.
class VictimList : public QWidget {
  Q_OBJECT
 public:
  explicit VictimList(QWidget* parent = nullptr);
  static QStringList columns();
  int rows() const;
  QString text(int row, int column) const;
  const VictimSource& source() const { return source_; }
  QString frameText() const;  // what the label above the rows says
  QString errorText() const;  // what the red line says ("" = hidden)
 public slots:
  void setVictims(const QVector<rc::gui::VictimRow>& victims);
  void setSource(const rc::gui::VictimSource& source);

 private:
  QTableWidget* table_;
  QLabel* frame_;
  QLabel* error_;
  VictimSource source_;
};

// The robot's path (odometry, m) seen from above.
class PathView : public SensorView {
  Q_OBJECT
 public:
  using SensorView::SensorView;
  int poses() const { return path_.size(); }
 public slots:
  void addPose(double x_m, double y_m, double yaw_rad);

 protected:
  void paintData(QPainter& p) override;

 private:
  QVector<QPointF> path_;
  double yaw_ = 0;
};

}  // namespace rc::gui

#include "views.hpp"

#include <QHeaderView>
#include <QLabel>
#include <QMouseEvent>
#include <QTableWidget>
#include <QVBoxLayout>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

namespace rc::gui {
namespace {
// Bounding box of points (QRectF::united ignores empty rectangles, so it cannot do this).
QRectF bounds(const QVector<QPointF>& pts) {
  if (pts.isEmpty()) return {};
  double x0 = pts[0].x(), x1 = x0, y0 = pts[0].y(), y1 = y0;
  for (const auto& q : pts) {
    x0 = std::min(x0, q.x());
    x1 = std::max(x1, q.x());
    y0 = std::min(y0, q.y());
    y1 = std::max(y1, q.y());
  }
  return QRectF(QPointF(x0, y0), QPointF(x1, y1));
}
}  // namespace

// ---------------------------------------------------------------- GraphView
GraphView::GraphView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(300, 200);
  setAutoFillBackground(true);
}

void GraphView::setNodes(QVector<GraphNode> nodes) {
  nodes_ = std::move(nodes);
  update();
}

void GraphView::setState(const QString& alias, bool alive) {
  for (auto& n : nodes_)
    if (n.alias == alias) {
      const auto s = alive ? GraphNode::State::Alive : GraphNode::State::Dead;
      if (n.state != s) {
        n.state = s;
        update();
      }
    }
}

void GraphView::setSelected(const QString& alias) {
  selected_ = alias;
  update();
}

QPointF GraphView::toWidget(QPointF scene) const {
  if (nodes_.isEmpty()) return scene;
  QVector<QPointF> pts;
  for (const auto& n : nodes_) pts.push_back(n.pos);
  const QRectF box = bounds(pts);
  const double margin = 60;
  const double sx = box.width() > 0 ? (width() - 2 * margin) / box.width() : 1;
  const double sy = box.height() > 0 ? (height() - 2 * margin) / box.height() : 1;
  const double s = std::min({sx, sy, 3.0});
  const QPointF c = box.center();
  return QPointF(width() / 2.0 + (scene.x() - c.x()) * s, height() / 2.0 + (scene.y() - c.y()) * s);
}

int GraphView::hit(QPointF p) const {
  for (int i = 0; i < nodes_.size(); ++i) {
    const QPointF d = toWidget(nodes_[i].pos) - p;
    if (std::hypot(d.x(), d.y()) <= std::max(18.0, nodes_[i].radius * 2)) return i;
  }
  return -1;
}

void GraphView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing);
  p.fillRect(rect(), QColor(250, 250, 250));
  auto rad = [](const GraphNode& n) { return std::max(18.0, n.radius * 2); };
  // Arrows from a component to what it depends on, as RoboComp's manager draws them.
  p.setPen(QPen(QColor(90, 90, 90), 1.5));
  for (const auto& n : nodes_)
    for (const auto& d : n.dependencies) {
      auto it = std::find_if(nodes_.begin(), nodes_.end(), [&](const GraphNode& m) { return m.alias == d; });
      if (it == nodes_.end()) continue;
      const QPointF a = toWidget(n.pos), b = toWidget(it->pos);
      const QPointF v = b - a;
      const double len = std::hypot(v.x(), v.y());
      if (len < 1) continue;
      const QPointF u = v / len;
      const QPointF from = a + u * rad(n), to = b - u * rad(*it);
      p.drawLine(from, to);
      const QPointF nrm(-u.y(), u.x());
      QPolygonF head({to, to - u * 10 + nrm * 5, to - u * 10 - nrm * 5});
      p.setBrush(QColor(90, 90, 90));
      p.drawPolygon(head);
    }
  for (const auto& n : nodes_) {
    const QPointF c = toWidget(n.pos);
    const double r = rad(n);
    QColor fill = n.state == GraphNode::State::Alive  ? QColor(60, 190, 80)
                  : n.state == GraphNode::State::Dead ? QColor(220, 60, 60)
                                                      : QColor(170, 170, 170);
    p.setBrush(fill);
    p.setPen(QPen(n.alias == selected_ ? QColor(30, 30, 200) : QColor(40, 40, 40), n.alias == selected_ ? 3 : 1));
    p.drawEllipse(c, r, r);
    p.setPen(Qt::black);
    p.drawText(QRectF(c.x() - 80, c.y() + r + 2, 160, 18), Qt::AlignHCenter | Qt::AlignTop, n.alias);
  }
}

void GraphView::mousePressEvent(QMouseEvent* e) {
  const int i = hit(e->pos());
  if (i < 0) return;
  setSelected(nodes_[i].alias);
  emit nodeSelected(nodes_[i].alias);
  if (e->button() == Qt::RightButton) emit nodeMenu(nodes_[i].alias, e->globalPos());
}

// ---------------------------------------------------------------- SensorView
SensorView::SensorView(QString title, QWidget* parent) : QWidget(parent), title_(std::move(title)) {
  setMinimumSize(200, 150);
}

void SensorView::setConnection(bool connected, const QString& why) {
  connected_ = connected;
  why_ = why;
  update();
}

void SensorView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing);
  p.fillRect(rect(), QColor(25, 25, 30));
  if (has_data_) paintData(p);
  p.setPen(QColor(230, 230, 230));
  p.drawText(rect().adjusted(6, 4, -6, -4), Qt::AlignLeft | Qt::AlignTop, title_);
  if (!connected_ || !has_data_) {
    p.setPen(connected_ ? QColor(230, 200, 90) : QColor(240, 110, 110));
    const QString text = connected_ ? (why_.isEmpty() ? QString("waiting for data") : why_)
                                    : "not connected" + (why_.isEmpty() ? QString() : "\n" + why_);
    p.drawText(rect().adjusted(10, 10, -10, -10), Qt::AlignCenter | Qt::TextWordWrap, text);
  }
}

// ---------------------------------------------------------------- PolarView
void PolarView::setLine(const QVector<QPointF>& line) {
  line_ = line;
  has_data_ = !line_.isEmpty();
  ++updates_;
  update();
}

void PolarView::paintData(QPainter& p) {
  double rmax = 0.5;
  for (const auto& ar : line_) rmax = std::max(rmax, ar.y());
  const QPointF c(width() / 2.0, height() * 0.55);
  const double s = 0.45 * std::min(width(), height()) / rmax;
  // Range rings every metre (or every 5 m when far), x forward drawn upwards.
  const double step = rmax > 10 ? 5 : 1;
  p.setPen(QColor(70, 70, 80));
  p.setBrush(Qt::NoBrush);
  for (double r = step; r <= rmax; r += step) {
    p.drawEllipse(c, r * s, r * s);
    p.drawText(c + QPointF(r * s + 2, -2), QString::number(r) + " m");
  }
  p.setPen(QPen(QColor(90, 220, 255), 2));
  for (const auto& ar : line_) {
    if (!(ar.y() > 0)) continue;
    const double a = ar.x(), r = ar.y();
    p.drawPoint(c + QPointF(-std::sin(a) * r * s, -std::cos(a) * r * s));
  }
  p.setBrush(QColor(255, 200, 0));
  p.setPen(Qt::NoPen);
  p.drawEllipse(c, 4, 4);
}

// ---------------------------------------------------------------- ImageView
void ImageView::setImage(const QImage& image) {
  image_ = image;
  has_data_ = !image_.isNull();
  ++updates_;
  update();
}

void ImageView::paintData(QPainter& p) {
  const QImage s = image_.scaled(size(), Qt::KeepAspectRatio, Qt::SmoothTransformation);
  p.drawImage(QPointF((width() - s.width()) / 2.0, (height() - s.height()) / 2.0), s);
}

// ---------------------------------------------------------------- ThermalView
QRgb ThermalView::colour(double t) {
  // "Iron": black, blue, purple, red, orange, yellow, white.
  static const double stops[][4] = {{0.0, 0, 0, 0},      {0.15, 30, 0, 120},  {0.35, 140, 0, 150}, {0.55, 230, 50, 30},
                                    {0.75, 255, 150, 0}, {0.9, 255, 230, 60}, {1.0, 255, 255, 255}};
  t = std::clamp(t, 0.0, 1.0);
  for (int i = 1; i < 7; ++i)
    if (t <= stops[i][0]) {
      const double u = (t - stops[i - 1][0]) / (stops[i][0] - stops[i - 1][0]);
      auto mix = [&](int k) { return int(stops[i - 1][k] + u * (stops[i][k] - stops[i - 1][k])); };
      return qRgb(mix(1), mix(2), mix(3));
    }
  return qRgb(255, 255, 255);
}

void ThermalView::setFrame(int w, int h, const QVector<float>& t) {
  if (w <= 0 || h <= 0 || t.size() < w * h) return;
  const auto [mn, mx] = std::minmax_element(t.begin(), t.begin() + w * h);
  min_c_ = *mn;
  max_c_ = std::max(*mx, *mn + 0.1f);
  image_ = QImage(w, h, QImage::Format_RGB32);
  for (int y = 0; y < h; ++y) {
    auto* row = reinterpret_cast<QRgb*>(image_.scanLine(y));
    for (int x = 0; x < w; ++x) row[x] = colour((t[y * w + x] - min_c_) / (max_c_ - min_c_));
  }
  has_data_ = true;
  ++updates_;
  update();
}

void ThermalView::paintData(QPainter& p) {
  const int legend_w = 70;
  const QRect area = rect().adjusted(0, 20, -legend_w, 0);
  const QImage s = image_.scaled(area.size(), Qt::KeepAspectRatio, Qt::SmoothTransformation);
  p.drawImage(QPointF(area.x() + (area.width() - s.width()) / 2.0, area.y() + (area.height() - s.height()) / 2.0), s);
  // Legend: the colour bar with the frame's range in °C.
  const QRect bar(width() - legend_w + 8, 30, 16, height() - 60);
  for (int y = 0; y < bar.height(); ++y) {
    p.setPen(QColor(colour(1.0 - double(y) / std::max(1, bar.height() - 1))));
    p.drawLine(bar.left(), bar.top() + y, bar.right(), bar.top() + y);
  }
  p.setPen(QColor(230, 230, 230));
  for (int k = 0; k <= 4; ++k) {
    const double v = max_c_ - k * (max_c_ - min_c_) / 4;
    const int y = bar.top() + k * (bar.height() - 1) / 4;
    p.drawLine(bar.right() + 1, y, bar.right() + 4, y);
    p.drawText(QPointF(bar.right() + 6, y + 4), QString::number(v, 'f', 1));
  }
  p.drawText(QPointF(bar.left(), bar.bottom() + 16), QString::fromUtf8("°C"));
}

// ---------------------------------------------------------------- CloudView
void CloudView::setPoints(const QVector<QVector3D>& pts) {
  points_ = pts;
  has_data_ = !points_.isEmpty();
  ++updates_;
  if (has_data_) {
    QVector3D lo = points_[0], hi = points_[0];
    for (const auto& q : points_) {
      lo = QVector3D(std::min(lo.x(), q.x()), std::min(lo.y(), q.y()), std::min(lo.z(), q.z()));
      hi = QVector3D(std::max(hi.x(), q.x()), std::max(hi.y(), q.y()), std::max(hi.z(), q.z()));
    }
    zmin_ = lo.z();
    zmax_ = std::max(hi.z(), lo.z() + 0.01f);
    centre_ = (lo + hi) / 2;
    scale_ = 0.9 / std::max(0.1f, (hi - lo).length() / 2);
  }
  update();
}

void CloudView::paintData(QPainter& p) {
  const double cy = std::cos(yaw_), sy = std::sin(yaw_), cp = std::cos(pitch_), sp = std::sin(pitch_);
  const double f = 0.5 * std::min(width(), height()) * scale_;
  const QPointF c(width() / 2.0, height() / 2.0);
  constexpr int kBins = 24;
  QVector<QPolygonF> bins(kBins);
  for (const auto& q : points_) {
    const QVector3D d = q - centre_;
    // Yaw about z, then pitch about the view's x axis; orthographic, z up on screen.
    const double x1 = cy * d.x() - sy * d.y(), y1 = sy * d.x() + cy * d.y();
    const double sx = x1, sz = cp * d.z() - sp * y1;
    const int b = std::clamp(int((q.z() - zmin_) / (zmax_ - zmin_) * (kBins - 1)), 0, kBins - 1);
    bins[b].push_back(c + QPointF(sx * f, -sz * f));
  }
  p.setRenderHint(QPainter::Antialiasing, false);
  for (int b = 0; b < kBins; ++b) {
    p.setPen(QPen(QColor::fromHsvF(0.66 * (1.0 - double(b) / (kBins - 1)), 0.9, 1.0), 1.5));
    p.drawPoints(bins[b]);
  }
  p.setPen(QColor(200, 200, 200));
  p.drawText(rect().adjusted(6, 4, -6, -4), Qt::AlignRight | Qt::AlignBottom,
             QString("%1 points, z %2..%3 m").arg(points_.size()).arg(zmin_, 0, 'f', 2).arg(zmax_, 0, 'f', 2));
}

void OrbitView::mousePressEvent(QMouseEvent* e) { last_ = e->pos(); }

void OrbitView::mouseMoveEvent(QMouseEvent* e) {
  const QPoint d = e->pos() - last_;
  last_ = e->pos();
  yaw_ += d.x() * 0.01;
  pitch_ = std::clamp(pitch_ + d.y() * 0.01, -1.5, 1.5);
  update();
}

void OrbitView::wheelEvent(QWheelEvent* e) {
  scale_ *= std::pow(1.0015, e->angleDelta().y());
  update();
}

// ---------------------------------------------------------------- MapView
QString MapView::modeName(Mode m) {
  switch (m) {
    case Mode::Height: return "height";
    case Mode::Rgb: return "RGB";
    case Mode::Temperature: return "temperature";
    case Mode::Binarised: return "binarised";
  }
  return {};
}

void MapView::setMap(const QVector<QVector3D>& xyz, const QVector<QRgb>& rgb, const QVector<float>& t, float hot_c) {
  xyz_ = xyz;
  rgb_ = rgb.size() == xyz.size() ? rgb : QVector<QRgb>();
  temp_ = t.size() == xyz.size() ? t : QVector<float>(xyz.size(), NAN);
  hot_c_ = hot_c;
  has_data_ = !xyz_.isEmpty();
  ++updates_;
  if (!has_data_) {
    update();
    return;
  }
  QVector3D lo = xyz_[0], hi = xyz_[0];
  for (const auto& q : xyz_) {
    lo = QVector3D(std::min(lo.x(), q.x()), std::min(lo.y(), q.y()), std::min(lo.z(), q.z()));
    hi = QVector3D(std::max(hi.x(), q.x()), std::max(hi.y(), q.y()), std::max(hi.z(), q.z()));
  }
  zmin_ = lo.z();
  zmax_ = std::max(hi.z(), lo.z() + 0.01f);
  centre_ = (lo + hi) / 2;
  scale_ = 0.9 / std::max(0.1f, (hi - lo).length() / 2);
  tmin_ = INFINITY;
  tmax_ = -INFINITY;
  for (float v : temp_)
    if (std::isfinite(v)) {
      tmin_ = std::min(tmin_, v);
      tmax_ = std::max(tmax_, v);
    }
  if (!(tmin_ <= tmax_)) tmin_ = 0, tmax_ = 1;
  tmax_ = std::max(tmax_, tmin_ + 0.1f);
  update();
}

void MapView::setMarkers(const QVector<MapMarker>& m) {
  markers_ = m;
  update();
}

void MapView::setVictimMarkers(const QVector<MapMarker>& m, const QString& frame) {
  victim_markers_ = m;
  victim_frame_ = frame;
  update();
}

void MapView::setPath(const QVector<QVector3D>& path) {
  path_ = path;
  update();
}

void MapView::setMode(Mode m) {
  mode_ = m;
  update();
}

QRgb MapView::colourOf(int i) const {
  const float t = temp_.value(i, NAN);
  switch (mode_) {
    case Mode::Height: {
      const double u = std::clamp((xyz_[i].z() - zmin_) / (zmax_ - zmin_), 0.0f, 1.0f);
      return QColor::fromHsvF(0.66 * (1.0 - u), 0.9, 1.0).rgb();
    }
    case Mode::Rgb:
      return rgb_.isEmpty() ? qRgb(160, 160, 160) : rgb_[i];
    case Mode::Temperature:
      return std::isfinite(t) ? ThermalView::colour((t - tmin_) / (tmax_ - tmin_)) : qRgb(90, 90, 90);
    case Mode::Binarised:
      if (!std::isfinite(t) || !std::isfinite(hot_c_)) return qRgb(90, 90, 90);
      return t >= hot_c_ ? qRgb(255, 40, 30) : qRgb(40, 90, 255);
  }
  return qRgb(255, 255, 255);
}

QPointF MapView::project(const QVector3D& q, double* depth) const {
  const double cy = std::cos(yaw_), sy = std::sin(yaw_), cp = std::cos(pitch_), sp = std::sin(pitch_);
  const double f = 0.5 * std::min(width(), height()) * scale_;
  const QVector3D d = q - centre_;
  // Yaw about z, then pitch about the view's x axis; orthographic, z up on screen.
  const double x1 = cy * d.x() - sy * d.y(), y1 = sy * d.x() + cy * d.y();
  const double sz = cp * d.z() - sp * y1;
  if (depth) *depth = sp * d.z() + cp * y1;  // larger = farther from the viewer
  return QPointF(width() / 2.0 + x1 * f, height() / 2.0 - sz * f);
}

void MapView::paintData(QPainter& p) {
  const int w = width(), h = height();
  QImage img(w, h, QImage::Format_ARGB32_Premultiplied);
  img.fill(Qt::transparent);
  std::vector<float> zbuf(size_t(w) * h, INFINITY);
  for (int i = 0; i < xyz_.size(); ++i) {
    double depth = 0;
    const QPointF s = project(xyz_[i], &depth);
    const int x = int(s.x()), y = int(s.y());
    if (x < 0 || y < 0 || x + 1 >= w || y + 1 >= h) continue;
    const QRgb c = colourOf(i);
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const size_t k = size_t(y + dy) * w + x + dx;
        if (depth < zbuf[k]) {
          zbuf[k] = float(depth);
          reinterpret_cast<QRgb*>(img.scanLine(y + dy))[x + dx] = c | 0xff000000u;
        }
      }
  }
  p.drawImage(0, 0, img);
  p.setRenderHint(QPainter::Antialiasing, true);
  if (path_.size() > 1) {
    QPolygonF line;
    for (const auto& q : path_) line << project(q);
    p.setPen(QPen(QColor(120, 255, 120), 2));
    p.drawPolyline(line);
  }
  // Victims not in the map frame (the odometry fallback) are dashed: they sit off the map by the
  // mapper's correction.
  const bool victims_off_map = !victim_frame_.isEmpty() && !victim_frame_.startsWith("map frame");
  for (const auto& m : victim_markers_ + markers_) {
    QColor c = m.kind == MapMarker::Kind::Victim ? QColor(255, 0, 255)
               : m.kind == MapMarker::Kind::Appeared ? QColor(0, 230, 230) : QColor(255, 150, 0);
    p.setPen(QPen(c, 2, m.kind == MapMarker::Kind::Victim && victims_off_map ? Qt::DashLine : Qt::SolidLine));
    const QVector3D hs = m.size / 2;
    QPointF v[8];
    for (int k = 0; k < 8; ++k)
      v[k] = project(m.centre + QVector3D(k & 1 ? hs.x() : -hs.x(), k & 2 ? hs.y() : -hs.y(), k & 4 ? hs.z() : -hs.z()));
    static const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (const auto& e : edges) p.drawLine(v[e[0]], v[e[1]]);
    // The label on a dark plate, so it reads over the points.
    const QPointF at = project(m.centre + QVector3D(0, 0, hs.z())) + QPointF(6, -6);
    const QRectF plate = QRectF(p.fontMetrics().boundingRect(m.label)).translated(at).adjusted(-3, -1, 3, 1);
    p.fillRect(plate, QColor(0, 0, 0, 190));
    p.drawText(at, m.label);
  }
  p.setPen(QColor(220, 220, 220));
  QString legend = QString("%1 points, colour: %2").arg(xyz_.size()).arg(modeName(mode_));
  if (mode_ == Mode::Temperature) legend += QString::fromUtf8(" %1..%2 °C").arg(tmin_, 0, 'f', 1).arg(tmax_, 0, 'f', 1);
  if (mode_ == Mode::Binarised && std::isfinite(hot_c_))
    legend += QString::fromUtf8(", hot ≥ %1 °C").arg(hot_c_, 0, 'f', 1);
  if (mode_ == Mode::Height) legend += QString(" z %1..%2 m").arg(zmin_, 0, 'f', 2).arg(zmax_, 0, 'f', 2);
  if (!victim_frame_.isEmpty()) legend += QString("; victims: %1, %2").arg(victim_markers_.size()).arg(victim_frame_);
  p.drawText(rect().adjusted(6, 4, -6, -4), Qt::AlignRight | Qt::AlignBottom, legend);
}

// ---------------------------------------------------------------- PathView
void PathView::addPose(double x, double y, double yaw) {
  const QPointF q(x, y);
  if (path_.isEmpty() || std::hypot(path_.last().x() - x, path_.last().y() - y) > 0.005) path_.push_back(q);
  if (path_.size() > 20000) path_.remove(0, 1000);
  yaw_ = yaw;
  has_data_ = true;
  ++updates_;
  update();
}

void PathView::paintData(QPainter& p) {
  const QRectF box = bounds(path_).adjusted(-1, -1, 1, 1);
  const double s = std::min((width() - 40) / box.width(), (height() - 40) / box.height());
  auto map = [&](QPointF q) {
    return QPointF(width() / 2.0 + (q.x() - box.center().x()) * s, height() / 2.0 - (q.y() - box.center().y()) * s);
  };
  p.setPen(QColor(60, 60, 70));
  for (double gx = std::floor(box.left()); gx <= box.right(); gx += 1)
    p.drawLine(map({gx, box.top()}), map({gx, box.bottom()}));
  for (double gy = std::floor(box.top()); gy <= box.bottom(); gy += 1)
    p.drawLine(map({box.left(), gy}), map({box.right(), gy}));
  QPolygonF line;
  for (const auto& q : path_) line << map(q);
  p.setPen(QPen(QColor(120, 230, 120), 2));
  p.drawPolyline(line);
  const QPointF h = map(path_.last());
  p.setPen(QPen(QColor(255, 200, 0), 2));
  p.drawLine(h, h + QPointF(std::cos(yaw_) * 15, -std::sin(yaw_) * 15));
}

VictimList::VictimList(QWidget* parent)
    : QWidget(parent), table_(new QTableWidget(this)), frame_(new QLabel(this)), error_(new QLabel(this)) {
  auto* l = new QVBoxLayout(this);
  l->setContentsMargins(0, 0, 0, 0);
  l->setSpacing(2);
  frame_->setObjectName("victimFrame");
  frame_->setWordWrap(true);
  error_->setObjectName("victimError");
  error_->setWordWrap(true);
  error_->setStyleSheet("color: #c01010; font-weight: bold");
  error_->hide();
  l->addWidget(frame_);
  l->addWidget(error_);
  l->addWidget(table_);
  setSource(source_);
  table_->setObjectName("victimTable");
  table_->setColumnCount(columns().size());
  table_->setHorizontalHeaderLabels(columns());
  table_->verticalHeader()->setVisible(false);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
}

QStringList VictimList::columns() {
  return {"id", "x (m)", "y (m)", "z (m)", "extent (m)", "posture", "peak °C", "mean °C", "confidence", "sweeps", "points"};
}

int VictimList::rows() const { return table_->rowCount(); }

QString VictimList::frameText() const { return frame_->text(); }
QString VictimList::errorText() const { return error_->isHidden() ? QString() : error_->text(); }

void VictimList::setSource(const VictimSource& s) {
  source_ = s;
  frame_->setText(s.text);
  // The odometry frame is a fallback: said in amber, so a glance tells it from the map frame.
  frame_->setStyleSheet(s.frame == VictimSource::Frame::Odometry ? "color: #b06000; font-weight: bold"
                        : s.frame == VictimSource::Frame::Map    ? "color: #106010"
                                                                 : "");
  error_->setText(s.error);
  error_->setVisible(!s.error.isEmpty());
}

QString VictimList::text(int row, int column) const {
  const auto* it = table_->item(row, column);
  return it ? it->text() : QString();
}

void VictimList::setVictims(const QVector<VictimRow>& victims) {
  QVector<VictimRow> v = victims;
  std::sort(v.begin(), v.end(), [](const VictimRow& a, const VictimRow& b) { return a.id < b.id; });
  table_->setRowCount(v.size());
  auto num = [](double x, int decimals) { return std::isfinite(x) ? QString::number(x, 'f', decimals) : QString("-"); };
  for (int r = 0; r < v.size(); ++r) {
    const VictimRow& x = v[r];
    const QStringList cells = {QString::number(x.id), num(x.position.x(), 2), num(x.position.y(), 2), num(x.position.z(), 2),
                               QString("%1 x %2 x %3").arg(num(x.extent.x(), 2), num(x.extent.y(), 2), num(x.extent.z(), 2)),
                               x.posture, num(x.peak_c, 1), num(x.mean_c, 1), num(x.confidence, 2),
                               QString::number(x.sweeps), QString::number(x.points)};
    for (int c = 0; c < cells.size(); ++c) table_->setItem(r, c, new QTableWidgetItem(cells[c]));
  }
}

}  // namespace rc::gui

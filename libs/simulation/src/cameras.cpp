#include <rc/simulation/cameras.hpp>

#include <algorithm>
#include <cmath>

namespace rc::simulator {

CameraSim::CameraSim(World& world, Config cfg, std::function<double()> time_scale, std::function<bool(double)> sleep)
    : world_(world), cfg_(std::move(cfg)), scale_(std::move(time_scale)), sleep_(std::move(sleep)),
      renderer_(world.config().scene), pan_(cfg_.pan) {
  cfg_.model.validate();
  if (!(cfg_.fps > 0 && cfg_.fps <= 200)) throw std::invalid_argument("camera: fps must be in (0, 200]");
  next_us_ = world_.now() + periodUs();
  keep_frames_ = std::max<size_t>(2, size_t(std::ceil(kKeepS * cfg_.fps)));
}

CameraSim::~CameraSim() { stop(); }

void CameraSim::start() {
  thread_ = std::thread([this] { loop(); });
}

void CameraSim::stop() {
  stop_ = true;
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

rc::geometry::Isometry3d CameraSim::T_world_optical(int64_t t) {
  rc::geometry::Isometry3d T = world_.T_world_robot(t) * cfg_.T_robot_mount;
  if (cfg_.thermal) {
    double q;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      q = pan_.angleAt(t);
    }
    rc::geometry::Isometry3d P = rc::geometry::Isometry3d::Identity();
    P.linear() = rc::geometry::Rz(q);
    T = T * P;
  }
  return T * cfg_.T_mount_optical;
}

void CameraSim::setPan(double angle, double speed) {
  // A limit sent as a float lands a hair outside it: put it on the limit.
  const auto& c = cfg_.pan;
  if (angle < c.min_angle_rad && angle > c.min_angle_rad - 1e-5) angle = c.min_angle_rad;
  if (angle > c.max_angle_rad && angle < c.max_angle_rad + 1e-5) angle = c.max_angle_rad;
  std::lock_guard<std::mutex> lock(mutex_);
  last_cmd_us_ = std::max(world_.now(), last_cmd_us_ + 1);
  pan_.moveTo(last_cmd_us_, angle, speed);
  pan_target_ = angle;
}

void CameraSim::sweepPan(double lo, double hi, double speed) {
  const auto& c = cfg_.pan;
  if (lo < c.min_angle_rad && lo > c.min_angle_rad - 1e-5) lo = c.min_angle_rad;
  if (hi > c.max_angle_rad && hi < c.max_angle_rad + 1e-5) hi = c.max_angle_rad;
  std::lock_guard<std::mutex> lock(mutex_);
  const int64_t t = std::max(world_.now(), last_cmd_us_ + 1);
  pan_.sweep(t, lo, hi, speed);
  last_cmd_us_ = t;
  pan_target_ = hi;
}

CameraSim::PanState CameraSim::pan() {
  const int64_t now = world_.now();
  std::lock_guard<std::mutex> lock(mutex_);
  const int64_t t = std::max(now, last_cmd_us_);
  return {pan_.angleAt(t), pan_target_, !pan_.reachedTarget(t)};
}

std::shared_ptr<const CameraFrame> CameraSim::frameAfter(int64_t after, int wait_ms) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto have = [&] { return stop_.load() || (!kept_.empty() && kept_.back()->id > after); };
  if (wait_ms > 0 && !have()) cv_.wait_for(lock, std::chrono::milliseconds(wait_ms), have);
  if (kept_.empty() || kept_.back()->id <= after) return nullptr;
  if (after < 0) return kept_.back();  // a new client starts at the newest frame
  // The next frame in order (the oldest kept if the client fell behind the history: the frames in
  // between expired unread, counted).
  for (const auto& f : kept_)
    if (f->id > after) {
      if (f->id > after + 1) expired_ += f->id - after - 1;
      return f;
    }
  return kept_.back();
}

int64_t CameraSim::periodUs() const { return int64_t(std::llround(1e6 / cfg_.fps)); }

void CameraSim::loop() {
  const int64_t period = periodUs();
  int64_t next = next_us_.load();
  int64_t id = 0;
  const size_t n = size_t(cfg_.model.width) * cfg_.model.height;
  while (!stop_) {
    const int64_t now = world_.now();
    if (now < next) {
      if (sleep_(std::min(0.05, double(next - now) * 1e-6 / scale_()))) break;
      continue;
    }
    if (now - next > 2 * period) {  // too slow: drop frames, keep the phase
      const int64_t skip_to = now - (now - next) % period;
      skipped_ += (skip_to - next) / period;
      next = skip_to;
      next_us_ = next;
    }
    auto f = std::make_shared<CameraFrame>();
    f->id = id++;
    f->stamp_us = next;
    const auto T = T_world_optical(next);
    if (cfg_.thermal) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        f->pan_rad = pan_.angleAt(next);
      }
      f->temperature_c.resize(n);
      renderer_.renderThermal(T, cfg_.model, cfg_.sensor, next, f->temperature_c.data());
    } else {
      f->bgr.resize(n * 3);
      renderer_.renderRgb(T, cfg_.model, f->bgr.data());
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      kept_.push_back(f);
      while (kept_.size() > keep_frames_) kept_.pop_front();
      pan_.forgetBefore(next - 10'000'000);
    }
    cv_.notify_all();
    ++rendered_;
    next += period;
    next_us_ = next;
  }
}

}  // namespace rc::simulator

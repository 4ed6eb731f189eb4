#pragma once
// laser3d's logic, free of Ice: the sweep state machine, argument checks, line and sweep assembly.
#include "drivers.hpp"

#include <rc/sensors/line_assembly.hpp>

#include <functional>
#include <map>
#include <mutex>
#include <optional>

namespace rc::laser3d {

// A bad call: names the argument and says why.
struct ArgumentError : std::invalid_argument {
  ArgumentError(std::string arg, const std::string& why)
      : std::invalid_argument(arg + ": " + why), argument(std::move(arg)), reason(why) {}
  std::string argument;
  std::string reason;
};

struct SweepCommand {
  double min_rad = 0, max_rad = 0, speed_rad_s = 0;
  bool once = false;
  int num_scans = 0;
};

struct SweepPlan {
  int n_scans = -1;     // -1 when continuous
  double period_s = 0;  // seconds per sweep
};

struct Status {
  bool sweeping = false;
  bool continuous = false;
  int sweeps_done = 0;
  int sweeps_requested = -1;
  SweepCommand command;
  double joint_rad = 0;
  int64_t lines_received = 0;
  bool hardware_ok = false;
  std::string last_error;
};

class Core {
 public:
  // joint_fit: the table angle per beam from a local fit of the encoder readings (Laser3D.JointFit).
  Core(const rc::runtime::Rig& rig, rc::sensors::LaserSpec spec, int history = 4,
       rc::sensors::JointFitConfig joint_fit = {});

  // Checks the arguments (throws ArgumentError), then programs the actuator.
  SweepPlan sweep(ActuatorDriver& act, const SweepCommand& cmd);
  void stop(ActuatorDriver& act);

  // Feeds what the drivers produced; calls on_line for every assembled line and on_sweep for
  // every completed sweep. Also advances the state machine (arrival at the start, once-mode end).
  void process(ActuatorDriver& act, std::vector<rc::sensors::RawScan>&& scans,
               const std::vector<rc::sensors::EncoderReading>& readings,
               const std::function<void(const rc::sensors::Line&)>& on_line,
               const std::function<void(std::shared_ptr<const rc::sensors::Sweep>)>& on_sweep);

  std::shared_ptr<const rc::sensors::Sweep> lastSweep() const;
  std::shared_ptr<const rc::sensors::Sweep> sweepById(int id) const;
  Status status() const;
  void setHardware(bool ok, const std::string& error);
  const rc::sensors::LaserSpec& spec() const { return spec_; }
  const rc::runtime::Rig& rig() const { return rig_; }
  // The period a sweep at this speed takes, s.
  double sweepPeriod(double min_rad, double max_rad, double speed) const;

 private:
  enum class Phase { Idle, MovingToStart, Sweeping };
  void validate(const SweepCommand& cmd) const;

  rc::runtime::Rig rig_;
  rc::sensors::LaserSpec spec_;
  int history_;
  mutable std::mutex mutex_;
  rc::sensors::LineAssembler lines_;
  rc::sensors::SweepAssembler sweeps_;
  Phase phase_ = Phase::Idle;
  SweepCommand cmd_;
  int64_t sweep_from_us_ = INT64_MAX;  // lines from this stamp on belong to the programmed sweep
  int sweeps_done_ = 0;
  int64_t lines_received_ = 0;
  double joint_ = 0;
  std::optional<rc::sensors::EncoderReading> prev_reading_;
  int still_count_ = 0;
  bool hardware_ok_ = false;
  std::string last_error_;
  std::map<int, std::shared_ptr<const rc::sensors::Sweep>> history_map_;
  std::shared_ptr<const rc::sensors::Sweep> last_;
};

}  // namespace rc::laser3d

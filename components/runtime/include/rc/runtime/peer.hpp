#pragma once
// What a component serves from, and whether it can serve now. A component's hardware (or the
// simulator, or the remote server standing in for it) is its peer; the objects made when the peer
// first answers (odometers, the laser's state machine, the intrinsics) live in an Attached<T>, so
// a servant can only reach them through a check of the peer's state. A call that the present
// state cannot serve is refused with NotReady, whose text names the operation, the state, the
// last error and what to start.
//
//   rt::Peer& base = c.peer("the base", "start the simulator (tools/rc run simulator)");
//   rt::Attached<Odometers> odo(base);
//   ... in the acquisition thread, once the base answers: odo.set(std::make_shared<Odometers>(...));
//   ... in a servant: auto o = odo.require("resetOdometer");   // throws NotReady unless attached
//
// runDevice(c, peer, open, step) keeps the peer's state: attached after open() returned, lost
// when step() throws, never attached until the first open(). Component::shutdown() moves every
// peer to shutting down, so calls still arriving are refused instead of touching what is torn down.
#include <chrono>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

namespace rc::runtime {

enum class PeerState {
  NeverAttached,  // has not answered since the component started
  Attached,       // answering
  Lost,           // answered before, does not now (the component reconnects by itself)
  ShuttingDown,   // the component is stopping (SIGTERM, killYourSelf)
};
// "never-attached", "attached", "lost", "shutting-down".
const char* toString(PeerState s);

// A call refused because of the component's state; what() says which state and what to do.
struct NotReady : std::runtime_error {
  NotReady(PeerState s, const std::string& why) : std::runtime_error(why), state(s) {}
  PeerState state;
};

class Peer {
 public:
  // component: "differentialrobot"; what: "the base"; hint: what to start or connect.
  Peer(std::string component, std::string what, std::string hint);
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;

  void attached();
  // The peer did not answer: NeverAttached stays so, Attached becomes Lost. error: why.
  void failed(const std::string& error);
  void shuttingDown();

  PeerState state() const;
  bool ready() const { return state() == PeerState::Attached; }
  std::string lastError() const;
  const std::string& what() const { return what_; }
  const std::string& hint() const { return hint_; }
  // Replaces the hint (e.g. once the driver is known).
  void setHint(std::string hint);

  // Throws NotReady unless attached; operation names the refused call.
  void require(const std::string& operation) const;
  // Why a call cannot be served now, e.g. "resetOdometer refused: the base has not answered since
  // differentialrobot started (state never-attached; last error: ...): start the simulator (...)".
  std::string refusal(const std::string& operation) const;

 private:
  std::string refusalLocked(const std::string& operation) const;
  std::string component_, what_, hint_;
  mutable std::mutex mutex_;
  PeerState state_ = PeerState::NeverAttached;
  std::string last_error_;
  std::chrono::steady_clock::time_point since_ = std::chrono::steady_clock::now();
};

// A value that exists once the peer has attached. Servants get it only through require() (the
// peer attached) or peek() (whatever was made last, nullptr before the first attach: for status
// reports and data already acquired). set() publishes it under the lock, so a servant thread
// never sees a half-made value.
template <class T>
class Attached {
 public:
  explicit Attached(const Peer& peer) : peer_(peer) {}
  void set(std::shared_ptr<T> v) {
    std::lock_guard<std::mutex> lock(mutex_);
    value_ = std::move(v);
  }
  std::shared_ptr<T> require(const std::string& operation) const {
    peer_.require(operation);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!value_) throw NotReady(PeerState::NeverAttached, peer_.refusal(operation));
    return value_;
  }
  std::shared_ptr<T> peek() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return value_;
  }
  const Peer& peer() const { return peer_; }

 private:
  const Peer& peer_;
  mutable std::mutex mutex_;
  std::shared_ptr<T> value_;
};

// Runs a servant's body; a NotReady becomes the Slice exception E constructed from its text
// (RoboCompGenericBase::HardwareFailedException, rc::HardwareFailed, ...).
template <class E, class F>
auto refuseAs(F&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const NotReady& e) {
    throw E(e.what());
  }
}

}  // namespace rc::runtime

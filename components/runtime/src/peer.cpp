#include <rc/runtime/peer.hpp>

#include <cmath>
#include <cstdio>

namespace rc::runtime {

const char* toString(PeerState s) {
  switch (s) {
    case PeerState::NeverAttached: return "never-attached";
    case PeerState::Attached: return "attached";
    case PeerState::Lost: return "lost";
    case PeerState::ShuttingDown: return "shutting-down";
  }
  return "unknown";
}

Peer::Peer(std::string component, std::string what, std::string hint)
    : component_(std::move(component)), what_(std::move(what)), hint_(std::move(hint)) {}

void Peer::attached() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (state_ == PeerState::ShuttingDown) return;
  state_ = PeerState::Attached;
  last_error_.clear();
  since_ = std::chrono::steady_clock::now();
}

void Peer::failed(const std::string& error) {
  std::lock_guard<std::mutex> lock(mutex_);
  last_error_ = error;
  if (state_ == PeerState::Attached) {
    state_ = PeerState::Lost;
    since_ = std::chrono::steady_clock::now();
  }
}

void Peer::shuttingDown() {
  std::lock_guard<std::mutex> lock(mutex_);
  state_ = PeerState::ShuttingDown;
  since_ = std::chrono::steady_clock::now();
}

PeerState Peer::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

std::string Peer::lastError() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_error_;
}

void Peer::setHint(std::string hint) {
  std::lock_guard<std::mutex> lock(mutex_);
  hint_ = std::move(hint);
}

void Peer::require(const std::string& operation) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (state_ != PeerState::Attached) throw NotReady(state_, refusalLocked(operation));
}

std::string Peer::refusal(const std::string& operation) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return refusalLocked(operation);
}

std::string Peer::refusalLocked(const std::string& operation) const {
  const double ago = std::chrono::duration<double>(std::chrono::steady_clock::now() - since_).count();
  char secs[32];
  std::snprintf(secs, sizeof secs, "%.1f s", ago);
  std::string s = (operation.empty() ? std::string("call") : operation) + " refused: ";
  switch (state_) {
    case PeerState::NeverAttached:
      s += what_ + " has not answered since " + component_ + " started";
      break;
    case PeerState::Lost:
      s += what_ + " stopped answering " + secs + " ago";
      break;
    case PeerState::ShuttingDown:
      return s + component_ + " is shutting down (state " + toString(state_) + "): start it again (tools/rc run " +
             component_ + ")";
    case PeerState::Attached:
      s += what_ + " is attached";
      break;
  }
  s += std::string(" (state ") + toString(state_);
  if (!last_error_.empty()) s += "; last error: " + last_error_;
  s += ")";
  // The driver's error often says what to start already; say it once.
  if (!hint_.empty() && last_error_.find(hint_) == std::string::npos) s += ": " + hint_;
  return s;
}

}  // namespace rc::runtime

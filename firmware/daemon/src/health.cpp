#include "facelight/daemon/health.hpp"

#include <utility>

namespace facelight::daemon {

std::size_t Heartbeats::add(std::string name) {
  Lock lock(mutex_);
  workers_.push_back(WorkerBeat{std::move(name), false, false, false, {}, 0, 0, "starting"});
  return workers_.size() - 1;
}

void Heartbeats::beat(std::size_t id, Timestamp now, std::uint64_t newItems) {
  Lock lock(mutex_);
  WorkerBeat& w = workers_.at(id);
  w.started = true;
  w.last = now;
  ++w.beats;
  w.items += newItems;
}

void Heartbeats::setState(std::size_t id, std::string state) {
  Lock lock(mutex_);
  workers_.at(id).state = std::move(state);
}

void Heartbeats::finish(std::size_t id, Timestamp now) {
  Lock lock(mutex_);
  WorkerBeat& w = workers_.at(id);
  w.started = w.finished = true;
  w.last = now;
  w.state = "finished";
}

void Heartbeats::fail(std::size_t id, std::string state) {
  Lock lock(mutex_);
  WorkerBeat& w = workers_.at(id);
  w.failed = true;
  w.state = std::move(state);
}

std::vector<WorkerBeat> Heartbeats::snapshot() const {
  Lock lock(mutex_);
  return workers_;
}

HealthVerdict judge(const std::vector<WorkerBeat>& workers, Timestamp now, Duration maxAge) {
  HealthVerdict v;
  std::string parts;
  for (const WorkerBeat& w : workers) {
    const bool stale = w.failed || (!w.finished && (!w.started || now - w.last > maxAge));
    if (stale) v.stale.push_back(w.name);
    if (!parts.empty()) parts += ", ";
    parts += w.name + " " + std::to_string(w.items) + " " + w.state;
  }
  v.healthy = maxAge > Duration::zero() && v.stale.empty();
  v.status = parts;
  if (!v.stale.empty()) {
    v.status += "; stale:";
    for (const std::string& s : v.stale) v.status += " " + s;
  }
  if (maxAge <= Duration::zero()) v.status += "; invalid heartbeat age";
  return v;
}

}  // namespace facelight::daemon

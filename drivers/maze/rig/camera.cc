// The maze rig's camera model.
#include "drivers/maze/rig/camera.h"

#include <cmath>

namespace trajlib::maze::rig {

Status ValidateCameraOptions(const CameraOptions& o) {
  if (!std::isfinite(o.period) || o.period <= 0) {
    return Status::InvalidArgument("camera period must be positive and finite");
  }
  if (!std::isfinite(o.latency) || o.latency < 0) {
    return Status::InvalidArgument("camera latency must be finite and not negative");
  }
  if (!std::isfinite(o.noise) || o.noise < 0) {
    return Status::InvalidArgument("camera noise must be finite and not negative");
  }
  return Status::Ok();
}

StatusOr<Camera> Camera::Create(const CameraOptions& options) {
  TRAJLIB_RETURN_IF_ERROR(ValidateCameraOptions(options));
  return Camera(options);
}

Camera::Camera(const CameraOptions& options) : options_(options), rng_(options.seed) {}

Eigen::Vector2d Camera::Noisy(const Eigen::Vector2d& p) {
  if (options_.noise <= 0) return p;
  std::normal_distribution<double> n(0.0, options_.noise);
  const double dx = n(rng_);
  const double dy = n(rng_);
  return p + Eigen::Vector2d(dx, dy);
}

MazeState Camera::Reset(double time, const Eigen::Vector2d& position) {
  history_.clear();
  history_.push_back({time, position});
  const Eigen::Vector2d before = Noisy(position);
  last_frame_ = Noisy(position);
  MazeState s;
  s.position = last_frame_;
  s.velocity = (last_frame_ - before) / options_.period;
  return s;
}

void Camera::Record(double time, const Eigen::Vector2d& position) {
  history_.push_back({time, position});
  // Keep what a frame can still ask for: the record at or before now - latency, and later ones.
  const double oldest = time - options_.latency;
  while (history_.size() > 2 && history_[1].time <= oldest) history_.pop_front();
}

Eigen::Vector2d Camera::TrueAt(double time) const {
  if (history_.empty()) return Eigen::Vector2d::Zero();
  if (time <= history_.front().time) return history_.front().position;
  for (size_t i = 1; i < history_.size(); ++i) {
    const Sample& b = history_[i];
    if (b.time >= time) {
      const Sample& a = history_[i - 1];
      const double span = b.time - a.time;
      const double w = span > 0 ? (time - a.time) / span : 1.0;
      return a.position + w * (b.position - a.position);
    }
  }
  return history_.back().position;
}

MazeState Camera::Frame(double time) {
  const Eigen::Vector2d p = Noisy(TrueAt(time - options_.latency));
  MazeState s;
  s.position = p;
  s.velocity = (p - last_frame_) / options_.period;
  last_frame_ = p;
  return s;
}

}  // namespace trajlib::maze::rig

// The marble maze simulator of thesis 1.2.1.
#include "drivers/maze/simulator.h"

#include <algorithm>
#include <cmath>

namespace trajlib::maze {
namespace {

constexpr double kNoHit = 2.0;
// A marble slower than this is at rest (m/s).
constexpr double kRestSpeed = 1e-9;
// After a hit, a normal speed below this is a resting contact: the marble slides along the wall
// instead of bouncing off it forever (m/s).
constexpr double kRestingContactSpeed = 2e-3;
// Distance kept from a wall's contact zone after a hit, against rounding (m).
constexpr double kSkin = 1e-9;
constexpr int kMaxEventsPerSubstep = 8;

}  // namespace

MazeSimulator::MazeSimulator(const Layout& layout, const SimParams& params)
    : layout_(layout), params_(params) {
  for (const Wall& w : layout_.AllWalls()) {
    Segment s;
    s.a = w.a;
    s.b = w.b;
    s.contact = layout_.ContactDistance(w);
    s.lo = w.a.cwiseMin(w.b).array() - s.contact;
    s.hi = w.a.cwiseMax(w.b).array() + s.contact;
    walls_.push_back(s);
  }
}

double MazeSimulator::EnterCircle(const Eigen::Vector2d& p, const Eigen::Vector2d& d,
                                  const Eigen::Vector2d& c, double r, double limit) {
  const Eigen::Vector2d f = p - c;
  const double cc = f.squaredNorm() - r * r;
  if (cc < 0) return 0.0;
  const double a = d.squaredNorm();
  if (a == 0) return kNoHit;
  const double b = 2 * f.dot(d);
  if (b >= 0) return kNoHit;  // moving away
  const double disc = b * b - 4 * a * cc;
  if (disc < 0) return kNoHit;
  const double s = (-b - std::sqrt(disc)) / (2 * a);
  return s >= 0 && s <= limit ? s : kNoHit;
}

double MazeSimulator::FirstContact(const Eigen::Vector2d& p, const Eigen::Vector2d& d,
                                   Eigen::Vector2d* normal) const {
  const Eigen::Vector2d q = p + d;
  const Eigen::Vector2d lo = p.cwiseMin(q), hi = p.cwiseMax(q);
  double best = kNoHit;
  for (const Segment& w : walls_) {
    if (hi.x() < w.lo.x() || lo.x() > w.hi.x() || hi.y() < w.lo.y() || lo.y() > w.hi.y()) {
      continue;  // the chord's box misses the wall's inflated box
    }
    const Eigen::Vector2d ab = w.b - w.a;
    const double len = ab.norm();
    if (len > 0) {
      // The two sides of the capsule: lines parallel to the wall at the contact distance.
      const Eigen::Vector2d t = ab / len;
      const Eigen::Vector2d n(-t.y(), t.x());
      const double h0 = (p - w.a).dot(n);
      const double side = h0 >= 0 ? 1.0 : -1.0;
      const double rate = d.dot(n) * side;  // < 0: approaching the wall's line
      if (rate < 0) {
        const double s = std::max(0.0, (std::abs(h0) - w.contact) / -rate);
        if (s < best) {
          const double u = (p + s * d - w.a).dot(t);
          if (u >= 0 && u <= len) {
            best = s;
            *normal = side * n;
          }
        }
      }
    }
    // The round ends of the capsule.
    for (const Eigen::Vector2d& c : {w.a, w.b}) {
      const double s = EnterCircle(p, d, c, w.contact, 1.0);
      if (s < best) {
        const Eigen::Vector2d at = p + s * d - c;
        const double norm = at.norm();
        if (norm > 0) {
          best = s;
          *normal = at / norm;
        }
      }
    }
  }
  return best;
}

void MazeSimulator::Depenetrate(Eigen::Vector2d* p, Eigen::Vector2d* v) const {
  for (const Segment& w : walls_) {
    const Eigen::Vector2d ab = w.b - w.a;
    const double len2 = ab.squaredNorm();
    const double u = len2 > 0 ? std::clamp((*p - w.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d closest = w.a + u * ab;
    const Eigen::Vector2d off = *p - closest;
    const double dist = off.norm();
    if (dist >= w.contact || dist == 0) continue;
    const Eigen::Vector2d n = off / dist;
    *p = closest + n * (w.contact + kSkin);
    const double vn = v->dot(n);
    if (vn < 0) *v -= vn * n;
  }
}

StepResult MazeSimulator::Step(const MazeState& state, const Eigen::Vector2d& force,
                               std::mt19937_64* noise_rng) const {
  const double m = params_.mass;
  const double friction = params_.friction * m * params_.gravity;  // N
  Eigen::Vector2d f = force;
  if (params_.noise > 0 && noise_rng != nullptr) {
    const double sigma = params_.noise * state.velocity.norm();
    if (sigma > 0) {
      std::normal_distribution<double> n(0.0, sigma);
      f += Eigen::Vector2d(n(*noise_rng), n(*noise_rng));
    }
  }
  StepResult out;
  Eigen::Vector2d p = state.position;
  Eigen::Vector2d v = state.velocity;
  const double h = params_.period / params_.substeps;
  for (int k = 0; k < params_.substeps; ++k) {
    double remaining = h;
    // Walls the marble rests against in this substep: motion into them is taken out.
    Eigen::Vector2d contacts[kMaxEventsPerSubstep];
    int n_contacts = 0;
    for (int event = 0; event < kMaxEventsPerSubstep && remaining > 0; ++event) {
      // Acceleration from the applied force and Coulomb friction against the motion (or, from
      // rest, against the force), with motion into resting contacts removed.
      Eigen::Vector2d a = Eigen::Vector2d::Zero();
      const double speed = v.norm();
      if (speed > kRestSpeed) {
        a = (f - friction * v / speed) / m;
      } else if (f.norm() > friction) {
        a = (f - friction * f / f.norm()) / m;
      }
      for (int c = 0; c < n_contacts; ++c) {
        const double an = a.dot(contacts[c]);
        if (an < 0) a -= an * contacts[c];
        const double vn = v.dot(contacts[c]);
        if (vn < 0) v -= vn * contacts[c];
      }
      // Friction may stop the marble within the step; it then stays (the force is below the
      // friction it has to overcome).
      double dt = remaining;
      Eigen::Vector2d v_end = v + a * dt;
      bool stops = false;
      if (v.norm() > kRestSpeed && v_end.dot(v) < 0 && f.norm() <= friction) {
        const double along0 = v.squaredNorm();
        const double along1 = v_end.dot(v);
        dt = remaining * along0 / (along0 - along1);
        v_end = Eigen::Vector2d::Zero();
        stops = true;
      }
      const Eigen::Vector2d d =
          stops ? Eigen::Vector2d(0.5 * v * dt) : Eigen::Vector2d(v * dt + 0.5 * a * dt * dt);
      Eigen::Vector2d normal(0, 0);
      const double s_wall = d.squaredNorm() > 0 ? FirstContact(p, d, &normal) : kNoHit;
      const double limit = std::min(1.0, s_wall);
      double s_event = kNoHit;
      for (size_t i = 0; i < layout_.holes.size(); ++i) {
        const double s = EnterCircle(p, d, layout_.holes[i].center, layout_.holes[i].radius, limit);
        if (s < s_event) {
          s_event = s;
          out.event = MazeEvent::kHole;
          out.hole = static_cast<int>(i);
        }
      }
      const double s_goal = EnterCircle(p, d, layout_.goal_center, layout_.goal_radius, limit);
      if (s_goal < s_event) {
        s_event = s_goal;
        out.event = MazeEvent::kGoal;
        out.hole = -1;
      }
      if (s_event <= limit) {
        out.state.position = p + s_event * d;
        out.state.velocity = v + a * (s_event * dt);
        return out;
      }
      if (s_wall <= 1.0) {
        const double t_hit = s_wall * dt;
        p += s_wall * d + normal * kSkin;
        v += a * t_hit;
        const double vn = v.dot(normal);
        if (vn < 0) v -= (1.0 + params_.restitution) * vn * normal;
        if (std::abs(v.dot(normal)) < kRestingContactSpeed && n_contacts < kMaxEventsPerSubstep) {
          v -= v.dot(normal) * normal;
          contacts[n_contacts++] = normal;
        }
        ++out.wall_hits;
        remaining -= t_hit;
        continue;
      }
      p += d;
      v = v_end;
      remaining = stops ? 0.0 : remaining - dt;
    }
    Depenetrate(&p, &v);
  }
  out.state.position = p;
  out.state.velocity = v;
  return out;
}

double MazeSimulator::MaxDistancePerPeriod(double max_force, double speed) const {
  const double a =
      std::max(0.0, max_force - params_.friction * params_.mass * params_.gravity) / params_.mass;
  const double t = params_.period;
  return speed * t + 0.5 * a * t * t;
}

SimulatorDriver::SimulatorDriver(const Layout& layout, const SimParams& params, uint64_t seed)
    : sim_(layout, params), rng_(seed) {}

MazeState SimulatorDriver::Reset(const MazeState& state) {
  state_ = state;
  return state_;
}

StepResult SimulatorDriver::Step(const Eigen::Vector2d& force) {
  StepResult r = sim_.Step(state_, force, &rng_);
  state_ = r.state;
  return r;
}

}  // namespace trajlib::maze

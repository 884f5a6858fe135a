// Trajectory stage: the grid of nodes (built whole or in a moving window) and
// its lookups. The nodes come from trajectory_envelope.cpp (the offset
// curve, rasterised) and trajectory_exact.cpp (each node and corner exact).
#include "trackride/trajectory.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <stdexcept>
#include <thread>

#include "trackride/trajectory_envelope.hpp"

namespace trackride {

double normal_angle_rad(double slope) { return std::atan2(1.0, -slope); }

const char* trajectory_fit_name(TrajectoryFit fit) { return fit == TrajectoryFit::kQuintic ? "quintic" : "cubic"; }

Trajectory::Trajectory(double wheel_radius_m, double x_begin_m, double step_m, std::vector<double> y_m,
                       std::vector<double> slope, std::vector<double> curvature,
                       std::vector<TrajectoryCorner> corners)
    : Trajectory(wheel_radius_m, x_begin_m, step_m, NodeVector(y_m.begin(), y_m.end()),
                 NodeVector(slope.begin(), slope.end()), NodeVector(curvature.begin(), curvature.end())) {
  for (std::size_t c = 0; c < corners.size(); ++c)
    if (curvature_.empty() || corners[c].node + 1 >= nodes_ || (c > 0 && !(corners[c].node > corners[c - 1].node)))
      throw std::invalid_argument("trajectory corners need a quintic and one interval each, in order, within the grid");
  corners_ = std::move(corners);
  index_corners();
}

Trajectory::Trajectory(double wheel_radius_m, double x_begin_m, double step_m, NodeVector y_m, NodeVector slope,
                       NodeVector curvature)
    : wheel_radius_m_(wheel_radius_m), x_begin_m_(x_begin_m), step_m_(step_m),
      inv_step_(1.0 / step_m), last_(static_cast<double>(y_m.size()) - 1.0), nodes_(y_m.size()),
      fit_(curvature.empty() ? TrajectoryFit::kCubic : TrajectoryFit::kQuintic), y_(std::move(y_m)),
      slope_(std::move(slope)), curvature_(std::move(curvature)) {
  if (!(wheel_radius_m > 0.0) || !(step_m > 0.0) || y_.size() < 2 || y_.size() != slope_.size() ||
      (!curvature_.empty() && curvature_.size() != y_.size()))
    throw std::invalid_argument("trajectory needs a positive radius and step and >= 2 nodes");
}

void Trajectory::index_corners() {
  corner_bits_.clear();
  if (corners_.empty()) return;
  corner_bits_.assign((y_.size() + 63) / 64, 0);
  for (const TrajectoryCorner& c : corners_) {
    const std::size_t j = c.node - first_;
    corner_bits_[j >> 6] |= std::uint64_t{1} << (j & 63);
  }
}

const TrajectoryCorner* Trajectory::corner_of_interval(std::size_t k) const {
  const auto c = std::lower_bound(corners_.begin(), corners_.end(), k,
                                  [](const TrajectoryCorner& corner, std::size_t node) { return corner.node < node; });
  return c != corners_.end() && c->node == k ? &*c : nullptr;
}

TrajectorySample Trajectory::corner_at(std::size_t j, double x_m) const {
  const std::size_t k = first_ + j;
  const TrajectoryCorner* c = corner_of_interval(k);
  const double x_j = x_begin_m_ + static_cast<double>(k) * step_m_;
  // The branch before the corner from node j to it, the branch after it from
  // it to node j + 1: each a quintic Hermite of its own, smooth, meeting the
  // other at the corner in height only.
  TrajectorySample s;
  if (x_m < c->x_m)
    s = hermite_at(x_j, c->x_m - x_j, {y_[j], slope_[j], curvature_[j]},
                   {c->y_m, c->slope_left, c->curvature_left_per_m}, x_m);
  else
    s = hermite_at(c->x_m, x_j + step_m_ - c->x_m, {c->y_m, c->slope_right, c->curvature_right_per_m},
                   {y_[j + 1], slope_[j + 1], curvature_[j + 1]}, x_m);
  s.beside_corner = true;
  return s;
}

TrajectorySample Trajectory::hermite_at(double x0, double h, const NodeValue& a, const NodeValue& b, double x_m) {
  TrajectorySample s;
  if (!(h > 0.0)) {  // a corner on the node itself: the branch's own end
    s.y_m = a.y;
    s.slope = a.slope;
    s.curvature_per_m = a.curvature;
    return s;
  }
  const double t = std::clamp((x_m - x0) / h, 0.0, 1.0), inv_h = 1.0 / h;
  const double p0 = a.y, m0 = a.slope * h, p1 = b.y, m1 = b.slope * h;
  if (!smooth_between(h, a.slope, b.slope, a.curvature, b.curvature)) {
    const double t2 = t * t, t3 = t2 * t;
    s.y_m = (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * m1;
    s.slope = ((6 * t2 - 6 * t) * (p0 - p1) + (3 * t2 - 4 * t + 1) * m0 + (3 * t2 - 2 * t) * m1) * inv_h;
    s.curvature_per_m = ((12 * t - 6) * (p0 - p1) + (6 * t - 4) * m0 + (6 * t - 2) * m1) * inv_h * inv_h;
    s.third_per_m2 = (12 * (p0 - p1) + 6 * (m0 + m1)) * inv_h * inv_h * inv_h;
    return s;
  }
  return quintic(p0, m0, a.curvature * h * h, p1, m1, b.curvature * h * h, inv_h, t);
}

std::pair<double, double> Trajectory::corners_around(double x_m) const {
  const auto after = std::upper_bound(corners_.begin(), corners_.end(), x_m,
                                      [](double x, const TrajectoryCorner& c) { return x < c.x_m; });
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return {after == corners_.begin() ? -kInf : std::prev(after)->x_m, after == corners_.end() ? kInf : after->x_m};
}

const TrajectoryCorner* Trajectory::corner_nearest(double x_m) const {
  const auto after = std::lower_bound(corners_.begin(), corners_.end(), x_m,
                                      [](const TrajectoryCorner& c, double x) { return c.x_m < x; });
  const TrajectoryCorner* best = after == corners_.end() ? nullptr : &*after;
  if (after != corners_.begin() && (!best || x_m - std::prev(after)->x_m < best->x_m - x_m)) best = &*std::prev(after);
  return best;
}

// The grid, the road and its smooth pieces: what every chunk is built from.
struct Trajectory::Source {
  const Road* road = nullptr;
  std::shared_ptr<const Road> owned;  // a windowed trajectory keeps its road
  double radius = 0, x_begin = 0, step = 0;
  std::size_t nodes = 0, chunk = 0;
  TrajectoryFit fit = TrajectoryFit::kCubic;
  std::vector<double> cuts;  // the pieces' ends: the range's ends and the kinks between
  TrajectoryCheck check;
  const std::atomic<int>* stop = nullptr;

  // `max_nodes`: kMaxTrajectoryNodes for a whole build; a windowed one holds
  // a few chunks, and its limit only keeps node indices exact in a double.
  Source(const Road& r, double radius_m, double x_begin_m, double x_end_m, double step_m, double max_nodes)
      : road(&r), radius(radius_m), x_begin(x_begin_m), step(step_m) {
    if (!(radius_m > 0.0)) throw std::invalid_argument("wheel radius must be positive");
    if (!(step_m > 0.0)) throw std::invalid_argument("trajectory step must be positive");
    if (!std::isfinite(x_begin_m) || !std::isfinite(x_end_m)) throw std::invalid_argument("trajectory range is not finite");
    if (!(x_end_m > x_begin_m)) throw std::invalid_argument("trajectory range is empty");
    const double n = std::ceil((x_end_m - x_begin_m) / step_m) + 1.0;
    if (!(n <= max_nodes)) {
      char what[256];
      std::snprintf(what, sizeof what,
                    "the trajectory over [%g, %g] m at a step of %g m would need %.3g nodes, more than the "
                    "limit of %.3g: give a coarser step or a shorter range", x_begin_m, x_end_m, step_m, n,
                    max_nodes);
      throw std::invalid_argument(what);
    }
    nodes = static_cast<std::size_t>(n);
    // Road points up to 2R beyond the grid can carry a grid node's highest centre.
    const double a = x_begin - 2.0 * radius;
    const double b = x_begin + static_cast<double>(nodes - 1) * step + 2.0 * radius;
    cuts.push_back(a);
    for (double k : road->kinks_m())
      if (k > a && k < b) cuts.push_back(k);
    cuts.push_back(b);
  }

  double node_x(std::size_t k) const { return x_begin + static_cast<double>(k) * step; }

  // Nodes [k0, k1) into y[0, k1 - k0), slope[...] and (quintic) curvature[...],
  // with the corners of the intervals they begin appended to `corners` in
  // order, in parts of a few ms of work with a look at the stop flag before
  // each. The parts are independent, so they are built on up to
  // trajectory_build_threads() threads, each writing its own slice: the same
  // nodes and corners as one thread's, bit for bit; of several failures the
  // first part's is thrown, as one thread would throw it.
  void build(std::size_t k0, std::size_t k1, double* y, double* slope, double* curvature,
             std::vector<TrajectoryCorner>& corners) const {
    constexpr std::size_t kPart = 1 << 16;
    const std::size_t parts = (k1 - k0 + kPart - 1) / kPart;
    const unsigned threads = static_cast<unsigned>(std::min<std::size_t>(trajectory_build_threads(), parts));
    std::vector<std::vector<TrajectoryCorner>> found(parts);
    auto part = [&](std::size_t p) {
      const std::size_t k = k0 + p * kPart;
      const std::size_t end = std::min(k1, k + kPart);
      if (curvature)
        build_exact_part(k, end, y + (k - k0), slope + (k - k0), curvature + (k - k0), found[p]);
      else
        envelope::rasterise(*road, cuts, radius, x_begin, step, nodes, k, end - k, y + (k - k0), slope + (k - k0),
                            nullptr);
    };
    if (threads <= 1) {
      for (std::size_t p = 0; p < parts; ++p) {
        if (stop && stop->load() != 0) throw Interrupted(stop->load());
        part(p);
      }
    } else {
      std::vector<std::exception_ptr> errors(parts);
      std::vector<char> built(parts, 0);
      std::atomic<std::size_t> next{0};
      auto worker = [&] {
        const SerialTrajectoryBuilds serial;  // a part is one thread's work
        for (std::size_t p = next++; p < parts; p = next++) {
          if (stop && stop->load() != 0) return;
          try {
            part(p);
            built[p] = 1;
          } catch (...) {
            errors[p] = std::current_exception();
          }
        }
      };
      std::vector<std::thread> pool;
      for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
      worker();
      for (std::thread& t : pool) t.join();
      for (std::size_t p = 0; p < parts; ++p) {
        if (errors[p]) std::rethrow_exception(errors[p]);
        if (!built[p]) throw Interrupted(stop->load());
      }
    }
    for (auto& f : found) corners.insert(corners.end(), f.begin(), f.end());
  }

  // The quintic's nodes [k0, k1), each exact, and the corners of the
  // intervals from k0 up to k1. The nodes are made with a halo of two on
  // either side (the next part makes the same ones, bit for bit): a node
  // takes a neighbour's branch where that reaches it higher (raise_node), and
  // the interval from the part's last node to the next part's first is its.
  void build_exact_part(std::size_t k0, std::size_t k1, double* y, double* slope, double* curvature,
                        std::vector<TrajectoryCorner>& corners) const {
    constexpr std::size_t kHalo = 2;
    const std::size_t lo = k0 >= kHalo ? k0 - kHalo : 0, hi = std::min(nodes, k1 + kHalo), n = hi - lo;
    // The part's nodes with their halo, in storage each thread keeps (fresh
    // pages for every part cost a tenth of a mobility run's build).
    thread_local std::vector<double> ys, slopes, curvatures;
    thread_local std::vector<envelope::NodeContact> contacts;
    ys.resize(n);
    slopes.resize(n);
    curvatures.assign(n, 0.0);
    contacts.resize(n);
    envelope::rasterise(*road, cuts, radius, x_begin, step, nodes, lo, n, ys.data(), slopes.data(), contacts.data());
    std::size_t hint = 0;
    for (std::size_t k = 0; k < n; ++k)
      envelope::polish_node(*road, radius, node_x(lo + k), contacts[k], hint, ys[k], slopes[k], curvatures[k]);
    // Where an interval is not one smooth quintic, each of its nodes may lie
    // on a branch lower than its neighbour's there: decided on the polished
    // nodes, applied after, so that no node's raise depends on another's.
    thread_local std::vector<char> rough;  // interval [k, k + 1], local indices
    rough.resize(n);
    for (std::size_t k = 0; k + 1 < n; ++k)
      rough[k] = !Trajectory::smooth_between(step, slopes[k], slopes[k + 1], curvatures[k], curvatures[k + 1]);
    struct Raise {
      std::size_t k;
      double y, slope, curvature;
      envelope::NodeContact contact;
    };
    std::vector<Raise> raises;
    for (std::size_t k = k0 - lo; k < n && lo + k <= k1; ++k) {
      const bool left = k > 0 && rough[k - 1], right = k + 1 < n && rough[k];
      if (!left && !right) continue;
      Raise r{k, ys[k], slopes[k], curvatures[k], contacts[k]};
      if (left) envelope::raise_node(*road, radius, node_x(lo + k), contacts[k - 1], r.contact, r.y, r.slope, r.curvature);
      if (right) envelope::raise_node(*road, radius, node_x(lo + k), contacts[k + 1], r.contact, r.y, r.slope, r.curvature);
      if (r.y != ys[k]) raises.push_back(r);
    }
    for (const Raise& r : raises) {
      ys[r.k] = r.y;
      slopes[r.k] = r.slope;
      curvatures[r.k] = r.curvature;
      contacts[r.k] = r.contact;
    }
    std::copy(ys.begin() + static_cast<std::ptrdiff_t>(k0 - lo), ys.begin() + static_cast<std::ptrdiff_t>(k1 - lo), y);
    std::copy(slopes.begin() + static_cast<std::ptrdiff_t>(k0 - lo), slopes.begin() + static_cast<std::ptrdiff_t>(k1 - lo),
              slope);
    std::copy(curvatures.begin() + static_cast<std::ptrdiff_t>(k0 - lo),
              curvatures.begin() + static_cast<std::ptrdiff_t>(k1 - lo), curvature);
    // An interval can hold a corner only where it is not one smooth quintic,
    // or its contacts are not on one forward stretch of the offset curve:
    // on one, x_b - x_a = integral of dx/ds from s_a to s_b, which their
    // trapezoid gives to 1 % but beside a cusp (each test alone can pass by
    // chance at a corner: the slopes' change matched the mean curvature to
    // 0.06 % at one of the ISO road's 500, where a branch near its cusp
    // curved at 33 1/m).
    thread_local std::vector<char> raised;
    raised.assign(n, 0);
    for (const Raise& r : raises) raised[r.k] = 1;
    auto may_hold_corner = [&](std::size_t a, std::size_t b) {
      if (raised[a] || raised[b] ? !Trajectory::smooth_between(step, slopes[a], slopes[b], curvatures[a], curvatures[b])
                                 : rough[a])
        return true;
      const envelope::NodeContact &ca = contacts[a], &cb = contacts[b];
      if (ca.arc || cb.arc) return ca.arc != cb.arc || ca.s != cb.s;
      if (ca.lo != cb.lo) return true;
      return !(std::abs(0.5 * (ca.dx_ds + cb.dx_ds) * (cb.s - ca.s) - step) <= 1e-2 * step);
    };
    for (std::size_t k = k0; k < k1 && k + 1 < hi; ++k) {
      const std::size_t a = k - lo, b = a + 1;
      if (!may_hold_corner(a, b)) continue;
      if (auto c = envelope::find_corner(*road, radius, k, node_x(k), node_x(k + 1), contacts[a], contacts[b]))
        corners.push_back(*c);
    }
  }
};

Trajectory Trajectory::build(const Road& road, double wheel_radius_m, double x_begin_m,
                             double x_end_m, double step_m, const std::atomic<int>* stop, TrajectoryFit fit) {
  Source src(road, wheel_radius_m, x_begin_m, x_end_m, step_m, kMaxTrajectoryNodes);
  src.stop = stop;
  const bool quintic = fit == TrajectoryFit::kQuintic;
  NodeVector y(src.nodes), slope(src.nodes), curvature(quintic ? src.nodes : 0);
  std::vector<TrajectoryCorner> corners;
  src.build(0, src.nodes, y.data(), slope.data(), quintic ? curvature.data() : nullptr, corners);
  Trajectory t(wheel_radius_m, x_begin_m, step_m, std::move(y), std::move(slope), std::move(curvature));
  t.corners_ = std::move(corners);
  t.index_corners();
  return t;
}

Trajectory Trajectory::windowed(std::shared_ptr<const Road> road, double wheel_radius_m,
                                double x_begin_m, double x_end_m, double step_m,
                                std::size_t chunk_nodes, double x_from_m, double x_to_m, TrajectoryCheck check,
                                const std::atomic<int>* stop, TrajectoryFit fit) {
  if (!road) throw std::invalid_argument("windowed trajectory needs a road");
  if (chunk_nodes < 2) throw std::invalid_argument("trajectory chunks need at least 2 nodes");
  auto src = std::make_shared<Source>(*road, wheel_radius_m, x_begin_m, x_end_m, step_m, kMaxWindowedTrajectoryNodes);
  src->owned = std::move(road);
  src->chunk = chunk_nodes;
  src->check = std::move(check);
  src->stop = stop;
  src->fit = fit;
  Trajectory t;
  t.fit_ = fit;
  t.wheel_radius_m_ = wheel_radius_m;
  t.x_begin_m_ = x_begin_m;
  t.step_m_ = step_m;
  t.inv_step_ = 1.0 / step_m;
  t.nodes_ = src->nodes;
  t.last_ = static_cast<double>(src->nodes) - 1.0;
  t.source_ = std::move(src);
  t.cover(x_from_m, x_to_m);
  return t;
}

void Trajectory::cover(double x_lo_m, double x_hi_m) {
  if (!source_) return;
  const Source& src = *source_;
  auto index = [&](double x) {
    const double u = (x - x_begin_m_) * inv_step_;
    return u <= 0.0 ? std::size_t{0} : u >= last_ ? nodes_ - 1 : static_cast<std::size_t>(u);
  };
  const std::size_t k_lo = index(x_lo_m), k_hi = std::min(nodes_ - 1, index(x_hi_m) + 1);
  if (!y_.empty() && k_lo >= first_ && k_hi < first_ + y_.size()) return;
  constexpr std::size_t kChunksHeld = 3;
  const std::size_t c = src.chunk;
  const std::size_t begin = k_lo / c * c;
  const std::size_t end = std::min(nodes_, begin + kChunksHeld * c);
  if (k_hi >= end)
    throw std::logic_error("trajectory window of " + std::to_string(kChunksHeld * c) +
                           " nodes is shorter than the span asked for");
  const bool quintic = fit_ == TrajectoryFit::kQuintic;
  NodeVector y(end - begin), slope(end - begin), curvature(quintic ? end - begin : 0);
  std::vector<TrajectoryCorner> corners;
  std::vector<std::size_t> built;
  for (std::size_t k0 = begin; k0 < end; k0 += c) {
    const std::size_t k1 = std::min(end, k0 + c);
    if (!y_.empty() && k0 >= first_ && k1 <= first_ + y_.size()) {  // held already
      auto keep = [&](const NodeVector& from, NodeVector& to) {
        std::copy(from.begin() + static_cast<std::ptrdiff_t>(k0 - first_),
                  from.begin() + static_cast<std::ptrdiff_t>(k1 - first_), to.begin() + static_cast<std::ptrdiff_t>(k0 - begin));
      };
      keep(y_, y);
      keep(slope_, slope);
      if (quintic) keep(curvature_, curvature);
      for (const TrajectoryCorner& corner : corners_)
        if (corner.node >= k0 && corner.node < k1) corners.push_back(corner);
      continue;
    }
    src.build(k0, k1, y.data() + (k0 - begin), slope.data() + (k0 - begin),
              quintic ? curvature.data() + (k0 - begin) : nullptr, corners);
    built.push_back(k0);
  }
  // Each new chunk is checked with its neighbours' nodes, where held, so that
  // no pair of consecutive nodes escapes the check.
  if (src.check)
    for (std::size_t k0 : built) {
      const std::size_t from = k0 > begin ? k0 - 1 : k0, to = std::min(end, k0 + c + 1);
      src.check(from, y.data() + (from - begin), to - from);
    }
  y_ = std::move(y);
  slope_ = std::move(slope);
  curvature_ = std::move(curvature);
  corners_ = std::move(corners);
  first_ = begin;
  index_corners();
}

}  // namespace trackride

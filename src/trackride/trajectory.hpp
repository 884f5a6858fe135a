// Nominal wheel-centre trajectory (paper eqs 15-17): for a wheel of radius R,
// the height of the highest wheel centre that touches the road at each x, i.e.
// the upper boundary of the road dilated by a disk of radius R.
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <utility>
#include <cstddef>
#include <functional>
#include <istream>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "trackride/errors.hpp"
#include "trackride/road.hpp"

namespace trackride {

/// Wheel-centre height and its derivatives at one x (ground frame).
struct TrajectorySample {
  double y_m = 0.0;             ///< centre height f_wc(x), m
  double slope = 0.0;           ///< d f_wc / dx; equals the road slope at the contact point
  double curvature_per_m = 0.0; ///< d^2 f_wc / dx^2, 1/m
  double third_per_m2 = 0.0;    ///< d^3 f_wc / dx^3 of the node interval's polynomial, 1/m^2
  double fourth_per_m3 = 0.0;   ///< d^4, 1/m^3 (the quintic's; 0 for the cubic)
  double fifth_per_m4 = 0.0;    ///< d^5, 1/m^4 (constant over a node interval of the quintic)
  /// From a node interval that holds a corner: its polynomial ends there, so
  /// it is no Taylor series beyond the corner (geometry.cpp looks up again).
  bool beside_corner = false;
};

/// A corner of the trajectory (docs/MODEL.md s4): where its slope jumps up,
/// because the contact jumps from one road point to another (a rigid wheel
/// bridging a dip, meeting a half-round's foot or a step's edge: a concave
/// kink of the road). A wheel with mass meets it as an impact (s11b). Ground
/// frame, m; the quintic fit's only.
struct TrajectoryCorner {
  std::size_t node = 0;     ///< it lies in node interval [node, node + 1] (global index)
  double x_m = 0, y_m = 0;  ///< where the branches meet
  double slope_left = 0, curvature_left_per_m = 0;    ///< the branch before x_m, at x_m
  double slope_right = 0, curvature_right_per_m = 0;  ///< the branch after it (slope_right > slope_left)
  double contact_left_m = 0, contact_right_m = 0;     ///< road abscissae the wheel touches on each
};

/// How a trajectory is held between its nodes (docs/MODEL.md s4).
enum class TrajectoryFit {
  /// The paper's "piecewise cubic fitted C1": heights and slopes at the
  /// nodes, a cubic Hermite between them, whose curvature jumps at every
  /// node. The paper's model (no wheel inertia on the road) does not feel it.
  kCubic,
  /// Heights, slopes and curvatures at the nodes, each the exact envelope's
  /// (the contact point solved to rounding), and a quintic Hermite between
  /// them: C2 between the kinks and steps the road really has, for the wheel
  /// inertia, whose right-hand side holds the curvature.
  kQuintic,
};
/// The name scenario and trajectory files use ("cubic", "quintic").
const char* trajectory_fit_name(TrajectoryFit fit);

/// The most nodes a trajectory may have (16 bytes each: 800 MB), so that a
/// long run or a fine grid is refused with a message rather than exhausting
/// memory. A windowed trajectory holds only a few chunks of them at a time.
constexpr double kMaxTrajectoryNodes = 5e7;
/// The most nodes of a windowed trajectory's grid (it holds a few chunks).
constexpr double kMaxWindowedTrajectoryNodes = 1e12;


/// Checks the heights of newly built nodes k_first .. k_first + count - 1
/// (global indices; with a node of each neighbouring chunk where held); throws
/// to refuse them (run.cpp refuses walls this way).
/// Storage for a trajectory's nodes. Arrays of 2 MB or more are asked of the
/// kernel in huge pages where it offers them (Linux transparent huge pages,
/// madvise): touching the 16 MB of a kilometre at 1 mm in 4 KB pages cost a
/// third of its build (docs/PERFORMANCE.md). Freed arrays of 256 KB to 16 MB
/// are kept (a few, process-wide) for the next array of their size class:
/// a sweep's cases build trajectories of a few sizes one after another, and
/// fresh pages cost a fault and the kernel's zeroing each.
void* allocate_nodes(std::size_t bytes);
void free_nodes(void* p, std::size_t bytes) noexcept;
template <class T>
struct NodeAllocator {
  using value_type = T;
  NodeAllocator() = default;
  template <class U>
  NodeAllocator(const NodeAllocator<U>&) {}
  T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / sizeof(T) / 2) throw std::bad_alloc();
    return static_cast<T*>(allocate_nodes(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept { free_nodes(p, n * sizeof(T)); }
  // NodeVector(n) leaves its values unset, as every build writes all of them
  // (zeroing first cost a pass over the memory).
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const NodeAllocator<U>&) const { return true; }
};
using NodeVector = std::vector<double, NodeAllocator<double>>;

using TrajectoryCheck = std::function<void(std::size_t k_first, const double* y_m, std::size_t count)>;

/// Tabulated on a uniform grid x_begin + k step (heights and slopes at nodes),
/// looked up in O(1) by a C1 cubic Hermite interpolant. Beyond the grid it
/// continues flat at the end heights, like the roads.
///
/// A windowed trajectory holds three chunks of the grid at a time and builds
/// the next ones as cover() is asked for them, dropping those behind, so that
/// a long run needs memory for the chunks alone. Every node is bit-identical
/// to the whole-grid build's (the road is sampled at the same abscissae), and
/// so is every lookup within the window; a lookup outside it is counted
/// (misses()) for the driver to stop on.
class Trajectory {
 public:
  /// Exact dilation of `road` by a disk of `wheel_radius_m` on the grid
  /// x_begin_m + k step_m, k = 0.. up to x_end_m. All lengths in m, step_m > 0.
  /// Throws std::domain_error naming x where no centre height is found (a
  /// road far steeper and sharper than any a vehicle rides, found by fuzzing:
  /// 310 m of rise within 0.1 m), std::invalid_argument for a bad grid or one
  /// of more than kMaxTrajectoryNodes, Interrupted when `stop` is
  /// set (checked every chunk, a few ms).
  static Trajectory build(const Road& road, double wheel_radius_m, double x_begin_m,
                          double x_end_m, double step_m, const std::atomic<int>* stop = nullptr,
                          TrajectoryFit fit = TrajectoryFit::kCubic);
  /// The same grid, held in windows of 3 chunks of `chunk_nodes` nodes (at
  /// least 2), first built to cover [x_from_m, x_to_m]. `check` sees every
  /// chunk as it is built. Throws as build().
  static Trajectory windowed(std::shared_ptr<const Road> road, double wheel_radius_m,
                             double x_begin_m, double x_end_m, double step_m,
                             std::size_t chunk_nodes, double x_from_m, double x_to_m,
                             TrajectoryCheck check = {},
                             const std::atomic<int>* stop = nullptr, TrajectoryFit fit = TrajectoryFit::kCubic);
  /// From tabulated nodes; slopes are d f_wc/dx at the nodes; with
  /// curvatures (d^2 f_wc/dx^2 at the nodes, as many) a quintic, else a cubic;
  /// a quintic's corners (one an interval at most, in order).
  Trajectory(double wheel_radius_m, double x_begin_m, double step_m, std::vector<double> y_m,
             std::vector<double> slope, std::vector<double> curvature = {},
             std::vector<TrajectoryCorner> corners = {});

  TrajectorySample at(double x_m) const {
    const double u = (x_m - x_begin_m_) * inv_step_;
    if (u <= 0.0) return first_ == 0 ? TrajectorySample{y_.front(), 0.0, 0.0} : miss(0);
    if (u >= last_) return first_ + y_.size() == nodes_ ? TrajectorySample{y_.back(), 0.0, 0.0} : miss(y_.size() - 1);
    const auto k = static_cast<std::size_t>(u);
    const std::size_t j = k - first_;  // wraps below the window
    if (j + 1 >= y_.size()) return miss(k < first_ ? 0 : y_.size() - 1);
    const double t = u - static_cast<double>(k);
    if (!corner_bits_.empty() && (corner_bits_[j >> 6] >> (j & 63) & 1u)) return corner_at(j, x_m);
    if (!curvature_.empty() && smooth_between(step_m_, slope_[j], slope_[j + 1], curvature_[j], curvature_[j + 1]))
      return quintic(y_[j], slope_[j] * step_m_, curvature_[j] * step_m_ * step_m_, y_[j + 1], slope_[j + 1] * step_m_,
                     curvature_[j + 1] * step_m_ * step_m_, inv_step_, t);
    const double y0 = y_[j], y1 = y_[j + 1];
    const double m0 = slope_[j] * step_m_, m1 = slope_[j + 1] * step_m_;
    const double t2 = t * t, t3 = t2 * t;
    TrajectorySample s;
    s.y_m = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * y1 +
            (t3 - t2) * m1;
    s.slope = ((6 * t2 - 6 * t) * (y0 - y1) + (3 * t2 - 4 * t + 1) * m0 + (3 * t2 - 2 * t) * m1) *
              inv_step_;
    s.curvature_per_m =
        ((12 * t - 6) * (y0 - y1) + (6 * t - 4) * m0 + (6 * t - 2) * m1) * inv_step_ * inv_step_;
    s.third_per_m2 = (12 * (y0 - y1) + 6 * (m0 + m1)) * inv_step_ * inv_step_ * inv_step_;
    return s;
  }

  /// The corners held (all of a whole trajectory's, a window's own), in x order.
  const std::vector<TrajectoryCorner>& corners() const { return corners_; }
  /// The abscissae of the last corner at or before x and the first after it
  /// (-inf, +inf where none is held), m.
  std::pair<double, double> corners_around(double x_m) const;
  /// The held corner nearest x, or null.
  const TrajectoryCorner* corner_nearest(double x_m) const;
  /// The corner of node interval k (global index, held), or null.
  const TrajectoryCorner* corner_of_interval(std::size_t k) const;

  /// Windowed: makes the nodes over [x_lo_m, x_hi_m] (clamped to the grid)
  /// present, building chunks ahead and dropping those behind. Throws as
  /// build(), or what the check throws; std::logic_error if the span is
  /// wider than the window. A whole trajectory already has every node.
  void cover(double x_lo_m, double x_hi_m);
  /// Lookups that fell outside the window (always 0 for a whole trajectory).
  std::size_t misses() const { return misses_; }
  bool is_windowed() const { return source_ != nullptr; }
  TrajectoryFit fit() const { return fit_; }

  double wheel_radius_m() const { return wheel_radius_m_; }
  double x_begin_m() const { return x_begin_m_; }
  double x_end_m() const { return x_begin_m_ + last_ * step_m_; }
  double step_m() const { return step_m_; }
  /// Nodes of the whole grid.
  std::size_t size() const { return nodes_; }
  /// Global indices of the nodes held now: [window_begin(), window_end()).
  std::size_t window_begin() const { return first_; }
  std::size_t window_end() const { return first_ + y_.size(); }
  /// Node k (global index, within the window).
  double node_y_m(std::size_t k) const { return y_[k - first_]; }
  double node_slope(std::size_t k) const { return slope_[k - first_]; }
  /// Node k's curvature (a quintic's; 0 for a cubic, which holds none).
  double node_curvature_per_m(std::size_t k) const { return curvature_.empty() ? 0.0 : curvature_[k - first_]; }
  /// The heights of the nodes held, from window_begin().
  const double* window_heights_m() const { return y_.data(); }

  struct Source;  // what a windowed trajectory builds its chunks from

 private:
  Trajectory() = default;
  Trajectory(double wheel_radius_m, double x_begin_m, double step_m, NodeVector y_m, NodeVector slope,
             NodeVector curvature);
  TrajectorySample miss(std::size_t j) const {
    ++misses_;
    return {y_[j], 0.0, 0.0};
  }
  // Whether an interval of length h whose end slopes and curvatures are
  // these holds one smooth function: the slope's change is the mean curvature
  // times the step, to h^3 f^(4) / 12. Not where it holds a kink of the
  // trajectory or a jump of the road's curvature (a C1 profile's points),
  // where the nodes' one-sided curvatures would make the quintic swing
  // (0.05 m on the ISO road, beside a cusp's 3.5e6 1/m). There the cubic of
  // the same heights and slopes serves; an interval with a corner is two
  // branches, each its own polynomial (corner_at).
  static bool smooth_between(double h, double m0, double m1, double c0, double c1) {
    const double dm = (m1 - m0) * h;
    const double mean_c = 0.5 * (c0 + c1) * h * h;
    const double scale = std::abs(dm) + 0.5 * (std::abs(c0) + std::abs(c1)) * h * h;
    return std::abs(dm - mean_c) <= 1e-2 * scale;
  }
  // The quintic Hermite y = sum a_i t^i, t in [0, 1), through heights p,
  // scaled slopes m = h y' and scaled curvatures c = h^2 y'' at both ends.
  static TrajectorySample quintic(double p0, double m0, double c0, double p1, double m1, double c1, double inv_step,
                                  double t) {
    const double d0 = p1 - p0 - m0 - 0.5 * c0, d1 = m1 - m0 - c0, d2 = c1 - c0;
    const double a3 = 10.0 * d0 - 4.0 * d1 + 0.5 * d2;
    const double a4 = -15.0 * d0 + 7.0 * d1 - d2;
    const double a5 = 6.0 * d0 - 3.0 * d1 + 0.5 * d2;
    const double a2 = 0.5 * c0;
    TrajectorySample s;
    s.y_m = p0 + t * (m0 + t * (a2 + t * (a3 + t * (a4 + t * a5))));
    s.slope = (m0 + t * (2.0 * a2 + t * (3.0 * a3 + t * (4.0 * a4 + t * 5.0 * a5)))) * inv_step;
    s.curvature_per_m = (2.0 * a2 + t * (6.0 * a3 + t * (12.0 * a4 + t * 20.0 * a5))) * inv_step * inv_step;
    const double i3 = inv_step * inv_step * inv_step;
    s.third_per_m2 = (6.0 * a3 + t * (24.0 * a4 + t * 60.0 * a5)) * i3;
    s.fourth_per_m3 = (24.0 * a4 + t * 120.0 * a5) * i3 * inv_step;
    s.fifth_per_m4 = 120.0 * a5 * i3 * inv_step * inv_step;
    return s;
  }
  struct NodeValue {
    double y, slope, curvature;
  };
  // The Hermite of one branch from x0 over h (a quintic, or the cubic where
  // its curvatures disagree with its slopes), at x.
  static TrajectorySample hermite_at(double x0, double h, const NodeValue& a, const NodeValue& b, double x_m);
  // Interval j (window index), which holds a corner.
  TrajectorySample corner_at(std::size_t j, double x_m) const;
  // corner_bits_ from corners_ and first_.
  void index_corners();

  double wheel_radius_m_ = 0, x_begin_m_ = 0, step_m_ = 0, inv_step_ = 0, last_ = 0;
  std::size_t nodes_ = 0, first_ = 0;
  TrajectoryFit fit_ = TrajectoryFit::kCubic;
  NodeVector y_, slope_, curvature_;  // curvature_: the quintic's only
  std::vector<TrajectoryCorner> corners_;   // held, by node
  std::vector<std::uint64_t> corner_bits_;  // a bit per held interval with a corner; empty: none
  std::shared_ptr<const Source> source_;
  mutable std::size_t misses_ = 0;
};

/// Contact-normal angle (rad, from +x, counter-clockwise) for a centre slope.
double normal_angle_rad(double slope);

/// CSV `x_m,y_m,normal_angle_rad,slope` (and `,curvature_per_m` for a
/// quintic) after comment lines `# wheel_radius_m=`, `# x_begin_m=`,
/// `# step_m=` and `# fit=`, every number with 17 digits, and after the row
/// of each node that begins a corner's interval the line `# corner=x_m,y_m,
/// slope_left,curvature_left_per_m,slope_right,curvature_right_per_m,
/// contact_left_m,contact_right_m`, so that reading it
/// back gives the same trajectory bit for bit. Writes to `path` via a
/// temporary file, a window at a time for a windowed trajectory (which it
/// moves); throws std::runtime_error on failure, and Interrupted (nothing
/// written) once `stop` is set.
void write_trajectory_csv(Trajectory& trajectory, const std::string& path, const std::atomic<int>* stop = nullptr);
/// Threads a trajectory build may use: every core, unless the calling
/// thread holds a SerialTrajectoryBuilds (it is one of a pool already: a
/// sweep's or a mobility search's worker), then 1. The nodes are the same
/// whatever the count.
unsigned trajectory_build_threads();

/// While alive, trajectories built on this thread use it alone.
class SerialTrajectoryBuilds {
 public:
  SerialTrajectoryBuilds();
  ~SerialTrajectoryBuilds();
  SerialTrajectoryBuilds(const SerialTrajectoryBuilds&) = delete;
  SerialTrajectoryBuilds& operator=(const SerialTrajectoryBuilds&) = delete;

 private:
  bool previous_;
};

/// One node of a trajectory (ground frame).
struct TrajectoryNode {
  double x_m = 0, y_m = 0, slope = 0;
  double curvature_per_m = 0;  ///< a quintic's node curvature; 0 for a cubic
  const TrajectoryCorner* corner = nullptr;  ///< the corner of the interval it begins, if any
};

/// Calls fn(node) for every node in order, moving a windowed trajectory
/// along; throws Interrupted once *stop is set (checked every 65536 nodes).
void for_each_trajectory_node(Trajectory& trajectory, const std::function<void(const TrajectoryNode&)>& fn,
                              const std::atomic<int>* stop = nullptr);
/// Reads what write_trajectory_csv wrote, or the 12-digit `x_m,y_m,
/// normal_angle_rad` files of earlier versions (a cubic, its slopes from the
/// angles); throws std::runtime_error naming the file and line on malformed
/// input.
Trajectory read_trajectory_csv(const std::string& path);
/// The same from a stream (a file's bytes read before), `path` naming it.
Trajectory read_trajectory_csv(std::istream& in, const std::string& path);

}  // namespace trackride

// Nominal wheel-centre trajectory (paper eqs 15-17): for a wheel of radius R,
// the height of the highest wheel centre that touches the road at each x, i.e.
// the upper boundary of the road dilated by a disk of radius R.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "trackride/road.hpp"

namespace trackride {

/// Wheel-centre height and its derivatives at one x (ground frame).
struct TrajectorySample {
  double y_m = 0.0;             ///< centre height f_wc(x), m
  double slope = 0.0;           ///< d f_wc / dx; equals the road slope at the contact point
  double curvature_per_m = 0.0; ///< d^2 f_wc / dx^2, 1/m
};

/// The most nodes a trajectory may have (16 bytes each: 800 MB), so that a
/// long run or a fine grid is refused with a message rather than exhausting
/// memory.
constexpr double kMaxTrajectoryNodes = 5e7;

/// Tabulated on a uniform grid (heights and slopes at nodes), looked up in
/// O(1) by a C1 cubic Hermite interpolant. Beyond the grid it continues flat
/// at the end heights, like the roads.
class Trajectory {
 public:
  /// Exact dilation of `road` by a disk of `wheel_radius_m` on the grid
  /// x_begin_m + k step_m, k = 0.. up to x_end_m. All lengths in m, step_m > 0.
  /// Throws std::domain_error naming x where no centre height is found (a
  /// road far steeper and sharper than any a vehicle rides, found by fuzzing:
  /// 310 m of rise within 0.1 m).
  static Trajectory build(const Road& road, double wheel_radius_m, double x_begin_m,
                          double x_end_m, double step_m);
  /// From tabulated nodes; slopes are d f_wc/dx at the nodes.
  Trajectory(double wheel_radius_m, double x_begin_m, double step_m, std::vector<double> y_m,
             std::vector<double> slope);

  TrajectorySample at(double x_m) const {
    const double u = (x_m - x_begin_m_) * inv_step_;
    if (u <= 0.0) return {y_.front(), 0.0, 0.0};
    if (u >= last_) return {y_.back(), 0.0, 0.0};
    const auto k = static_cast<std::size_t>(u);
    const double t = u - static_cast<double>(k);
    const double y0 = y_[k], y1 = y_[k + 1];
    const double m0 = slope_[k] * step_m_, m1 = slope_[k + 1] * step_m_;
    const double t2 = t * t, t3 = t2 * t;
    TrajectorySample s;
    s.y_m = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * y1 +
            (t3 - t2) * m1;
    s.slope = ((6 * t2 - 6 * t) * (y0 - y1) + (3 * t2 - 4 * t + 1) * m0 + (3 * t2 - 2 * t) * m1) *
              inv_step_;
    s.curvature_per_m =
        ((12 * t - 6) * (y0 - y1) + (6 * t - 4) * m0 + (6 * t - 2) * m1) * inv_step_ * inv_step_;
    return s;
  }

  double wheel_radius_m() const { return wheel_radius_m_; }
  double x_begin_m() const { return x_begin_m_; }
  double x_end_m() const { return x_begin_m_ + last_ * step_m_; }
  double step_m() const { return step_m_; }
  std::size_t size() const { return y_.size(); }
  double node_y_m(std::size_t k) const { return y_[k]; }
  double node_slope(std::size_t k) const { return slope_[k]; }

 private:
  double wheel_radius_m_, x_begin_m_, step_m_, inv_step_, last_;
  std::vector<double> y_, slope_;
};

/// Contact-normal angle (rad, from +x, counter-clockwise) for a centre slope.
double normal_angle_rad(double slope);

/// CSV `x_m,y_m,normal_angle_rad` after a `# wheel_radius_m=R` comment line.
/// Writes to `path` via a temporary file; throws std::runtime_error on failure.
void write_trajectory_csv(const Trajectory& trajectory, const std::string& path);
/// Reads what write_trajectory_csv wrote; throws std::runtime_error naming the
/// file and line on malformed input.
Trajectory read_trajectory_csv(const std::string& path);

}  // namespace trackride

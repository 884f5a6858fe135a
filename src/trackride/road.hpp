// Road profiles y = f(x) in the ground frame (x forward, y up, metres).
// Stage 1 of the pipeline: road -> trajectory -> geometry -> band -> tension
// -> dynamics -> integrator -> output.
#pragma once

#include <cstddef>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace trackride {

/// Height and slope of the road at one abscissa.
struct RoadSample {
  double y_m = 0.0;    ///< road height f(x), m
  double slope = 0.0;  ///< df/dx, dimensionless
  double curvature_per_m = 0.0;  ///< d^2f/dx^2, 1/m (right-hand value at a knot)
  double third_per_m2 = 0.0;     ///< d^3f/dx^3, 1/m^2 (right-hand; the quintic trajectory's node polish)
};

/// A road profile. Every road is continuous; its slope may jump at the points
/// kinks_m() lists (a linear profile's vertices), and is continuous elsewhere.
class Road {
 public:
  virtual ~Road() = default;
  /// f(x) and f'(x) at x (m). At a kink the slope returned is the right one.
  /// `hint` is a cursor for profiles evaluated at increasing x; any value is valid.
  virtual RoadSample at(double x_m, std::size_t& hint) const = 0;
  RoadSample at(double x_m) const {
    std::size_t hint = 0;
    return at(x_m, hint);
  }
  /// Heights f(x0 + k dx), k = 0 .. count - 1, into `out`: at(x).y_m to
  /// rounding, for the nodes of the band resting on the ground (ground.hpp),
  /// which need no derivatives (a sine's override steps its phase by a
  /// rotation instead of a sine per node).
  virtual void heights_m(double x0_m, double dx_m, int count, double* out) const;
  /// Left-hand slope at x (differs from at(x).slope only at a kink).
  virtual double slope_left(double x_m) const { return at(x_m).slope; }
  /// Abscissae (m, ascending) where the slope is discontinuous.
  virtual std::vector<double> kinks_m() const { return {}; }
  /// Appends the abscissae in [from_m, to_m] (ascending) where the pieces of a
  /// measured profile join; analytic roads have none.
  virtual void append_knots_m(double /*from_m*/, double /*to_m*/, std::vector<double>& /*out*/) const {}
  /// An analytic road's bounds (flat, sine, pit; the others return nullopt):
  /// the largest curvature f'' it reaches, 1/m, and the shortest length over
  /// which it changes, m (1/k for a sine, sigma for a pit): its n-th
  /// derivative is at most about its height / length^n. Below 1/R no wheel
  /// of radius R bridges a dip, and the trajectory is as smooth as the road
  /// (the default trajectory step, Scenario::trajectory_step_m).
  struct Smoothness {
    double max_curvature_per_m, length_m;
  };
  virtual std::optional<Smoothness> smoothness() const { return std::nullopt; }
};

/// f(x) = height.
class FlatRoad final : public Road {
 public:
  explicit FlatRoad(double height_m = 0.0) : height_m_(height_m) {}
  using Road::at;
  RoadSample at(double x_m, std::size_t& hint) const override;
  std::optional<Smoothness> smoothness() const override {
    return Smoothness{0.0, std::numeric_limits<double>::infinity()};
  }
 private:
  double height_m_;
};

/// Paper eq 21: f(x) = A sin(2 pi omega x), omega the spatial frequency in 1/m.
class SineRoad final : public Road {
 public:
  SineRoad(double amplitude_m, double frequency_per_m);
  using Road::at;
  RoadSample at(double x_m, std::size_t& hint) const override;
  void heights_m(double x0_m, double dx_m, int count, double* out) const override;
  /// A k^2 in the troughs over 1 / k, k = 2 pi omega.
  std::optional<Smoothness> smoothness() const override {
    return Smoothness{amplitude_m_ * wavenumber_rad_per_m_ * wavenumber_rad_per_m_, 1.0 / wavenumber_rad_per_m_};
  }
 private:
  double amplitude_m_, wavenumber_rad_per_m_;
};

/// Paper eq 22 read as a pit (docs/PAPER.md): f(x) = -depth exp(-(x - x0)^2 / sigma2).
class PitRoad final : public Road {
 public:
  PitRoad(double depth_m, double sigma2_m2, double center_m);
  using Road::at;
  RoadSample at(double x_m, std::size_t& hint) const override;
  /// 2 depth / sigma2 at the bottom (f'' = f (u^2 - 2 / sigma2), largest at
  /// u = 0), over sigma.
  std::optional<Smoothness> smoothness() const override {
    return Smoothness{2.0 * depth_m_ / sigma2_m2_, std::sqrt(sigma2_m2_)};
  }
 private:
  double depth_m_, sigma2_m2_, center_m_;
};

/// A half-round obstacle (a half cylinder of radius h lying on flat ground at
/// y = 0): f(x) = sqrt(h^2 - (x - x0)^2) for |x - x0| < h, else 0. Its feet
/// are true corners (kinks_m) where the tangent turns vertical; the slope
/// there is given as +-1e9 (within 1e-9 rad of vertical) so that the offset
/// curve stays finite.
class HalfRoundRoad final : public Road {
 public:
  HalfRoundRoad(double height_m, double center_m);
  using Road::at;
  RoadSample at(double x_m, std::size_t& hint) const override;
  double slope_left(double x_m) const override;
  std::vector<double> kinks_m() const override { return {center_m_ - height_m_, center_m_ + height_m_}; }
 private:
  double height_m_, center_m_;
};

/// A measured profile through points (x_k, y_k), x strictly increasing, fitted
/// by a C1 monotone piecewise cubic (Fritsch-Carlson PCHIP, which does not
/// overshoot a step), by a C2 cubic spline (its curvature continuous at the
/// points: for smooth, band-limited profiles such as the random roads, whose
/// curvature the wheel inertia feels), both with end slopes 0 so that the
/// flat continuation joins C1, or piecewise linearly. Outside [x_0, x_n] the
/// road continues flat at the end heights.
class ProfileRoad final : public Road {
 public:
  enum class Interpolation { kCubic, kLinear, kSpline };
  /// Throws std::invalid_argument naming the first bad point.
  ProfileRoad(std::vector<double> x_m, std::vector<double> y_m, Interpolation interpolation);
  using Road::at;
  RoadSample at(double x_m, std::size_t& hint) const override;
  double slope_left(double x_m) const override;
  std::vector<double> kinks_m() const override;
  void append_knots_m(double from_m, double to_m, std::vector<double>& out) const override;
  double x_begin_m() const { return x_.front(); }
  double x_end_m() const { return x_.back(); }

 private:
  std::size_t locate(double x_m, std::size_t hint) const;
  void spline_slopes();
  std::vector<double> x_, y_, dydx_;  // dydx_: node slopes of the cubic
  Interpolation interpolation_;
};

}  // namespace trackride

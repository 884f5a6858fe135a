#include "trackride/road.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace trackride {

void Road::heights_m(double x0_m, double dx_m, int count, double* out) const {
  std::size_t hint = 0;
  for (int k = 0; k < count; ++k) out[k] = at(x0_m + k * dx_m, hint).y_m;
}

RoadSample FlatRoad::at(double, std::size_t&) const { return {height_m_, 0.0, 0.0}; }

SineRoad::SineRoad(double amplitude_m, double frequency_per_m)
    : amplitude_m_(amplitude_m), wavenumber_rad_per_m_(2.0 * std::numbers::pi * frequency_per_m) {}

RoadSample SineRoad::at(double x_m, std::size_t&) const {
  const double phase = wavenumber_rad_per_m_ * x_m;
  const double k = wavenumber_rad_per_m_;
  const double y = amplitude_m_ * std::sin(phase);
  const double slope = amplitude_m_ * k * std::cos(phase);
  return {y, slope, -k * k * y, -k * k * slope};
}

void SineRoad::heights_m(double x0_m, double dx_m, int count, double* out) const {
  // sin(a + k d) as the imaginary part of e^{ia} (e^{id})^k: the rounding
  // grows by about 1e-16 per step, far below the nodes' 1e-9 m tolerance.
  const double a = wavenumber_rad_per_m_ * x0_m, d = wavenumber_rad_per_m_ * dx_m;
  double s = std::sin(a), c = std::cos(a);
  const double sd = std::sin(d), cd = std::cos(d);
  for (int k = 0; k < count; ++k) {
    out[k] = amplitude_m_ * s;
    const double s_next = s * cd + c * sd;
    c = c * cd - s * sd;
    s = s_next;
  }
}

PitRoad::PitRoad(double depth_m, double sigma2_m2, double center_m)
    : depth_m_(depth_m), sigma2_m2_(sigma2_m2), center_m_(center_m) {}

RoadSample PitRoad::at(double x_m, std::size_t&) const {
  const double d = x_m - center_m_;
  const double y = -depth_m_ * std::exp(-d * d / sigma2_m2_);
  const double u = -2.0 * d / sigma2_m2_;
  // f = -D e^g with g' = u, g'' = -2 / sigma2: f''' = f (u^3 + 3 u g'').
  return {y, y * u, y * (u * u - 2.0 / sigma2_m2_), y * u * (u * u - 6.0 / sigma2_m2_)};
}

namespace {
constexpr double kSheerSlope = 1e9;  // a half-round's foot: vertical, kept finite
}  // namespace

HalfRoundRoad::HalfRoundRoad(double height_m, double center_m) : height_m_(height_m), center_m_(center_m) {
  if (!(height_m > 0.0) || !std::isfinite(height_m) || !std::isfinite(center_m))
    throw std::invalid_argument("a half-round needs a positive height and a finite centre");
}

RoadSample HalfRoundRoad::at(double x_m, std::size_t&) const {
  const double d = x_m - center_m_;
  if (d < -height_m_ || d >= height_m_) return {0.0, 0.0, 0.0};
  const double h2 = height_m_ * height_m_, y2 = h2 - d * d;
  if (d == -height_m_ || !(y2 > h2 * 1e-18)) return {std::sqrt(std::max(y2, 0.0)), d < 0 ? kSheerSlope : -kSheerSlope, 0.0};
  const double y = std::sqrt(y2);
  const double slope = -d / y;
  // f'' = -h^2 / y^3, f''' = 3 h^2 y' / y^4 = -3 h^2 d / y^5
  return {y, std::clamp(slope, -kSheerSlope, kSheerSlope), -h2 / (y2 * y), -3.0 * h2 * d / (y2 * y2 * y)};
}

double HalfRoundRoad::slope_left(double x_m) const {
  const double d = x_m - center_m_;
  if (d == -height_m_) return 0.0;  // the flat before the obstacle
  if (d == height_m_) return -kSheerSlope;  // its back face, coming down
  std::size_t hint = 0;
  return at(x_m, hint).slope;
}

ProfileRoad::ProfileRoad(std::vector<double> x_m, std::vector<double> y_m,
                         Interpolation interpolation)
    : x_(std::move(x_m)), y_(std::move(y_m)), interpolation_(interpolation) {
  if (x_.size() != y_.size()) throw std::invalid_argument("x and y have different lengths");
  if (x_.size() < 2) throw std::invalid_argument("a profile needs at least 2 points");
  for (std::size_t k = 0; k < x_.size(); ++k) {
    if (!std::isfinite(x_[k]) || !std::isfinite(y_[k]))
      throw std::invalid_argument("point " + std::to_string(k + 1) + " is not a finite number");
    if (k > 0 && !(x_[k] > x_[k - 1]))
      throw std::invalid_argument("x_m is not strictly increasing at point " +
                                  std::to_string(k + 1));
  }
  const std::size_t n = x_.size();
  dydx_.assign(n, 0.0);
  if (interpolation_ == Interpolation::kSpline) {
    spline_slopes();
    return;
  }
  // Fritsch-Carlson: harmonic mean of neighbouring secants, zero at extrema,
  // so a step in the data does not overshoot. End slopes are 0 (flat joins).
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double h0 = x_[k] - x_[k - 1], h1 = x_[k + 1] - x_[k];
    const double d0 = (y_[k] - y_[k - 1]) / h0, d1 = (y_[k + 1] - y_[k]) / h1;
    if (d0 * d1 > 0.0) {
      const double w0 = 2.0 * h1 + h0, w1 = h1 + 2.0 * h0;
      dydx_[k] = (w0 + w1) / (w0 / d0 + w1 / d1);
    }
  }
}

// The clamped cubic spline as a Hermite cubic: node slopes m_k with the
// curvature continuous at every interior node, h_k m_{k-1} + 2 (h_{k-1} +
// h_k) m_k + h_{k-1} m_{k+1} = 3 (h_k d_{k-1} + h_{k-1} d_k) (d the secants),
// and m_0 = m_n = 0; the system is diagonally dominant, solved by the Thomas
// algorithm in O(n).
void ProfileRoad::spline_slopes() {
  const std::size_t n = x_.size();
  if (n < 3) return;
  std::vector<double> upper(n, 0.0), rhs(n, 0.0);  // the eliminated system, rows 1 .. n - 2
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double h0 = x_[k] - x_[k - 1], h1 = x_[k + 1] - x_[k];
    const double d0 = (y_[k] - y_[k - 1]) / h0, d1 = (y_[k + 1] - y_[k]) / h1;
    const double lower = k > 1 ? h1 : 0.0;  // m_0 = 0 drops the first row's lower term
    const double diagonal = 2.0 * (h0 + h1) - lower * upper[k - 1];
    upper[k] = (k + 2 < n ? h0 : 0.0) / diagonal;  // m_n = 0 drops the last row's upper term
    rhs[k] = (3.0 * (h1 * d0 + h0 * d1) - lower * rhs[k - 1]) / diagonal;
  }
  for (std::size_t k = n - 2; k >= 1; --k) dydx_[k] = rhs[k] - upper[k] * dydx_[k + 1];
}

std::size_t ProfileRoad::locate(double x_m, std::size_t hint) const {
  // Interval k with x_k <= x < x_{k+1}; the hint makes sweeps O(1).
  const std::size_t last = x_.size() - 2;
  if (hint > last) hint = last;
  if (x_[hint] <= x_m && x_m < x_[hint + 1]) return hint;
  if (hint + 2 < x_.size() && x_[hint + 1] <= x_m && x_m < x_[hint + 2]) return hint + 1;
  const auto it = std::upper_bound(x_.begin(), x_.end(), x_m);
  const std::size_t k = static_cast<std::size_t>(it - x_.begin());
  return std::min(k == 0 ? 0 : k - 1, last);
}

RoadSample ProfileRoad::at(double x_m, std::size_t& hint) const {
  // Right-hand values: at the first vertex the first segment's slope.
  if (x_m < x_.front()) return {y_.front(), 0.0, 0.0};
  if (x_m >= x_.back()) return {y_.back(), 0.0, 0.0};
  const std::size_t k = locate(x_m, hint);
  hint = k;
  const double h = x_[k + 1] - x_[k];
  const double secant = (y_[k + 1] - y_[k]) / h;
  if (interpolation_ == Interpolation::kLinear) return {y_[k] + secant * (x_m - x_[k]), secant, 0.0};
  const double t = (x_m - x_[k]) / h;
  const double t2 = t * t, t3 = t2 * t;
  const double m0 = dydx_[k] * h, m1 = dydx_[k + 1] * h;
  const double y = (2 * t3 - 3 * t2 + 1) * y_[k] + (t3 - 2 * t2 + t) * m0 +
                   (-2 * t3 + 3 * t2) * y_[k + 1] + (t3 - t2) * m1;
  const double dy = ((6 * t2 - 6 * t) * y_[k] + (3 * t2 - 4 * t + 1) * m0 +
                     (-6 * t2 + 6 * t) * y_[k + 1] + (3 * t2 - 2 * t) * m1) / h;
  const double d2y = ((12 * t - 6) * (y_[k] - y_[k + 1]) + (6 * t - 4) * m0 + (6 * t - 2) * m1) /
                     (h * h);
  const double d3y = (12 * (y_[k] - y_[k + 1]) + 6 * (m0 + m1)) / (h * h * h);
  return {y, dy, d2y, d3y};
}

double ProfileRoad::slope_left(double x_m) const {
  if (interpolation_ != Interpolation::kLinear || x_m <= x_.front() || x_m > x_.back())
    return at(x_m).slope;
  const auto it = std::lower_bound(x_.begin(), x_.end(), x_m);  // x_{k} >= x
  const std::size_t k = static_cast<std::size_t>(it - x_.begin());
  return (y_[k] - y_[k - 1]) / (x_[k] - x_[k - 1]);
}

void ProfileRoad::append_knots_m(double from_m, double to_m, std::vector<double>& out) const {
  for (auto it = std::lower_bound(x_.begin(), x_.end(), from_m); it != x_.end() && *it <= to_m; ++it)
    out.push_back(*it);
}

std::vector<double> ProfileRoad::kinks_m() const {
  if (interpolation_ != Interpolation::kLinear) return {};
  return x_;  // every vertex, the two ends included (joins to the flat continuation)
}

}  // namespace trackride

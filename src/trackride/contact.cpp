#include "trackride/contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace trackride {
namespace {

// Derivative of half the squared distance along the road, and its derivative.
struct DistanceSlope {
  double g, dg;
  RoadSample road;
};

DistanceSlope distance_slope(const Road& road, const Vec2& c, double x, std::size_t& hint) {
  const RoadSample s = road.at(x, hint);
  const double dy = s.y_m - c.y();
  return {(x - c.x()) + dy * s.slope, 1.0 + s.slope * s.slope + dy * s.curvature_per_m, s};
}

// Root of g in [a, b] with g(a) < 0 <= g(b): Newton kept inside the bracket,
// bisection whenever Newton leaves it or the curvature term makes dg <= 0.
double refine(const Road& road, const Vec2& c, double a, double b, std::size_t& hint) {
  double x = 0.5 * (a + b);
  for (int it = 0; it < 100 && b - a > 1e-13; ++it) {
    const DistanceSlope d = distance_slope(road, c, x, hint);
    if (d.g < 0.0)
      a = x;
    else
      b = x;
    const double newton = d.dg > 0.0 ? x - d.g / d.dg : a - 1.0;
    const double next = (newton > a && newton < b) ? newton : 0.5 * (a + b);
    if (std::abs(next - x) < 1e-14) break;
    x = next;
  }
  return x;
}

}  // namespace

bool find_road_contacts(const Road& road, const Vec2& c, double radius_m, WheelContacts& out) {
  out.count = 0;
  out.clearance_m = std::numeric_limits<double>::infinity();
  std::size_t hint = 0;
  if (c.y() <= road.at(c.x(), hint).y_m) return false;
  const double h = radius_m / 8.0;
  const long first = static_cast<long>(std::floor((c.x() - radius_m) / h));
  const long last = static_cast<long>(std::ceil((c.x() + radius_m) / h));
  std::vector<double>& xs = out.samples_m;
  xs.clear();
  for (long k = first; k <= last; ++k) xs.push_back(static_cast<double>(k) * h);
  const std::size_t grid = xs.size();
  road.append_knots_m(xs.front(), xs.back(), xs);
  if (xs.size() > grid) std::inplace_merge(xs.begin(), xs.begin() + static_cast<long>(grid), xs.end());
  double x_prev = xs[0];
  double g_prev = distance_slope(road, c, x_prev, hint).g;
  for (std::size_t k = 1; k < xs.size(); ++k) {
    const double x = xs[k];
    if (!(x > x_prev)) continue;  // a knot on a grid point
    const double g = distance_slope(road, c, x, hint).g;
    if (g_prev < 0.0 && g >= 0.0) {
      const double xm = refine(road, c, x_prev, x, hint);
      const Vec2 p{xm, road.at(xm, hint).y_m};
      const Vec2 d = c - p;
      const double dist = d.norm();
      out.clearance_m = std::min(out.clearance_m, dist - radius_m);
      if (dist < radius_m && out.count < kMaxContactsPerWheel)
        out.contact[out.count++] = {p, d / dist, radius_m - dist};
    }
    x_prev = x;
    g_prev = g;
  }
  return true;
}

void trajectory_contact(const Trajectory& trajectory, const Vec2& c, double radius_m, WheelContacts& out) {
  out.count = 0;
  TrajectorySample at = trajectory.at(c.x());
  const double gap = c.y() - at.y_m;
  if (gap >= 0.0) {
    out.clearance_m = gap / std::sqrt(1.0 + at.slope * at.slope);
    return;
  }
  // Foot point of W on the curve: stationary distance, Newton from x_W.
  double x = c.x();
  for (int it = 0; it < 8; ++it) {
    const double dy = at.y_m - c.y();
    const double g = (x - c.x()) + dy * at.slope;
    const double dg = 1.0 + at.slope * at.slope + dy * at.curvature_per_m;
    const double step = dg > 0.0 ? g / dg : g / (1.0 + at.slope * at.slope);
    x -= step;
    at = trajectory.at(x);
    if (std::abs(step) <= 1e-13 * (1.0 + std::abs(x))) break;
  }
  const double n_y = 1.0 / std::sqrt(1.0 + at.slope * at.slope);
  const Vec2 n{-at.slope * n_y, n_y};
  const double delta = n.dot(Vec2{x, at.y_m} - c);
  out.clearance_m = -delta;
  if (!(delta > 0.0)) return;
  RoadContact& contact = out.contact[0];
  contact.normal = n;
  contact.penetration_m = delta;
  contact.road_point = c - (radius_m - delta) * n;
  out.count = 1;
}

}  // namespace trackride

#include "trackride/contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace trackride {
namespace {

// Derivative g of half the squared distance from c to the curve (x, f(x))
// along x, and its derivative: g = (x - x_c) + (f - y_c) f', dg = 1 + f'^2 +
// (f - y_c) f''.
struct DistanceSlope {
  double g, dg;
};

DistanceSlope distance_slope(const Vec2& c, double x, double f, double slope, double curvature) {
  const double dy = f - c.y();
  return {(x - c.x()) + dy * slope, 1.0 + slope * slope + dy * curvature};
}

// Root of g in [a, b] with g(a) < 0 <= g(b): Newton from `start` (the
// bracket's middle if outside it) kept inside the bracket, bisection whenever
// Newton leaves it or the curvature term makes dg <= 0. `converged_step`
// > 0 ends it once a Newton step is that small (else it goes on until the
// bracket is 1e-13 wide, as the traditional model's search always has).
template <class Slope>
double refine(double a, double b, Slope slope, double start = HUGE_VAL, double converged_step = 0.0) {
  double x = start > a && start < b ? start : 0.5 * (a + b);
  for (int it = 0; it < 100 && b - a > 1e-13; ++it) {
    const DistanceSlope d = slope(x);
    if (d.g < 0.0)
      a = x;
    else
      b = x;
    const double newton = d.dg > 0.0 ? x - d.g / d.dg : a - 1.0;
    if (d.dg > 0.0 && std::abs(newton - x) <= converged_step) return newton;
    const double next = (newton > a && newton < b) ? newton : 0.5 * (a + b);
    if (std::abs(next - x) < 1e-14) break;
    x = next;
  }
  return x;
}

// Samples of g between x_W and the far end of the foot point's bracket where
// g has the same sign at both.
constexpr int kFootScan = 16;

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
  auto road_slope = [&](double x) {
    const RoadSample s = road.at(x, hint);
    return distance_slope(c, x, s.y_m, s.slope, s.curvature_per_m);
  };
  double x_prev = xs[0];
  double g_prev = road_slope(x_prev).g;
  for (std::size_t k = 1; k < xs.size(); ++k) {
    const double x = xs[k];
    if (!(x > x_prev)) continue;  // a knot on a grid point
    const double g = road_slope(x).g;
    if (g_prev < 0.0 && g >= 0.0) {
      const double xm = refine(x_prev, x, road_slope);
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
  // The foot point F of W on the curve (|W - F| stationary). The nearest
  // point lies within the vertical depth of W, and g at x_W says on which
  // side of x_W the distance falls: the first sign change of g from x_W
  // toward that side, refined by Newton kept in its bracket (a bare Newton
  // cycled between node intervals whose curvatures differ).
  auto slope = [&](double x) {
    const TrajectorySample s = trajectory.at(x);
    return distance_slope(c, x, s.y_m, s.slope, s.curvature_per_m);
  };
  const double depth = -gap;
  double x = c.x();
  const DistanceSlope d0 = distance_slope(c, x, at.y_m, at.slope, at.curvature_per_m);
  if (d0.g != 0.0) {
    const double side = d0.g > 0.0 ? -1.0 : 1.0;  // the distance falls this way
    auto crosses = [&](double to) { return d0.g > 0.0 ? slope(to).g < 0.0 : slope(to).g >= 0.0; };
    // The far end first (one lookup where the curve is smooth), else the
    // first of kFootScan steps out to it where g has changed sign.
    double near = x, far = x + side * depth;
    bool found = crosses(far);
    for (int k = 1; !found && k < kFootScan; ++k) {
      const double next = x + side * depth * (static_cast<double>(k) / kFootScan);
      found = crosses(next);
      (found ? far : near) = next;
    }
    if (found) {
      const double newton = d0.dg > 0.0 ? x - d0.g / d0.dg : HUGE_VAL;  // Newton's first step from x_W
      const double converged = 1e-13 * (1.0 + std::abs(x));
      x = side > 0.0 ? refine(near, far, slope, newton, converged) : refine(far, near, slope, newton, converged);
    }
  }
  // At a corner of the trajectory (its slope jumps up, so g jumps from
  // negative to positive) the nearest point is the corner itself, and the
  // normal points from the centre to it, between its branches' normals.
  Vec2 n;
  double delta;
  const TrajectoryCorner* corner = trajectory.corner_nearest(x);
  if (corner && std::abs(corner->x_m - x) <= 1e-9 * (1.0 + std::abs(x))) {
    x = corner->x_m;
    at = trajectory.at(x);
    const Vec2 to{x - c.x(), corner->y_m - c.y()};
    delta = to.norm();
    n = to / delta;
  } else {
    at = trajectory.at(x);
    const double n_y = 1.0 / std::sqrt(1.0 + at.slope * at.slope);
    n = Vec2{-at.slope * n_y, n_y};
    delta = n.dot(Vec2{x, at.y_m} - c);
  }
  out.clearance_m = -delta;
  if (!(delta > 0.0)) return;
  RoadContact& contact = out.contact[0];
  contact.normal = n;
  contact.penetration_m = delta;
  contact.road_point = c - (radius_m - delta) * n;
  out.count = 1;
}

}  // namespace trackride

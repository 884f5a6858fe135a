// Exact stage of the trajectory: the quintic's node values, each the exact
// envelope at its node (eq 17 solved for the contact point), and the corners
// between nodes, where the envelope's contact jumps from one branch of the
// offset curve to another and its slope jumps up (docs/MODEL.md s4).
#include "trackride/trajectory_envelope.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace trackride::envelope {

// dx/ds of the offset curve below which a point is taken as a cusp (the
// road's curvature radius R there).
constexpr double kCusp = 1e-6;

namespace {


// A centre on one branch of the offset curve, with the road abscissa it
// touches; ok false where the branch does not reach.
struct BranchPoint {
  bool ok = false;
  double s = 0, y_m = 0, slope = 0, curvature_per_m = 0;
  double dx_ds = 1;  // the offset curve's rate there (1 on an arc)
};

constexpr int kFoldSamples = 8;

// dx/ds of the offset curve at road abscissa s (eq 15 differentiated).
double offset_rate(const RoadSample& r, double radius) {
  const double iq = 1.0 / std::sqrt(1.0 + r.slope * r.slope);
  return 1.0 - radius * r.curvature_per_m * iq * iq * iq;
}

// Whether the offset curve of piece c moves forward (dx/ds > 0) all the way
// from s0 to s1: checked at kFoldSamples points between and on both sides of
// every knot of a profile between them (a cubic piece's curvature is largest
// at its ends, where a fold of a profile begins). A fold narrower than the
// samples on an analytic road is a corner too small to resolve at this grid,
// and the branches either side are taken as one, as the grid takes them.
bool moves_forward(const Road& road, double radius, const NodeContact& c, double s0, double s1, std::size_t& hint,
                   std::vector<double>& knots) {
  const double lo = std::min(s0, s1), hi = std::max(s0, s1);
  const double inside = 1e-12 * std::max(1.0, std::abs(hi));
  auto forward = [&](double s) {
    return offset_rate(road.at(std::clamp(s, c.lo + inside, c.hi - inside), hint), radius) > 0.0;
  };
  for (int k = 1; k < kFoldSamples; ++k)
    if (!forward(lo + (hi - lo) * k / kFoldSamples)) return false;
  knots.clear();
  road.append_knots_m(lo, hi, knots);
  for (double s : knots)
    if (s > lo + inside && s < hi - inside && (!forward(s - inside) || !forward(s + inside))) return false;
  return true;
}

// The centre at abscissa x on the branch that carries contact c: on a kink's
// arc, the circle of radius R about the corner, within the arc's range; on a
// smooth piece, eq 17 solved by Newton from c's abscissa within the piece,
// each step kept on the forward stretch of the offset curve c lies on
// (halved while it would land where dx/ds <= 0 or move x the wrong way, and
// refused if it would cross a fold), bisecting once the root is bracketed
// where Newton would leave the bracket (it cycles across a knot of a
// profile, where the curvature jumps), so that the root is on c's own branch.
BranchPoint branch_at(const Road& road, double radius, const NodeContact& c, double x, std::size_t& hint,
                      std::vector<double>& knots) {
  BranchPoint p;
  if (c.arc) {
    const double d = x - c.s, h2 = radius * radius - d * d;
    if (!(x >= c.lo && x <= c.hi) || !(h2 > 0.0)) return p;
    const double h = std::sqrt(h2);
    return {true, c.s, road.at(c.s, hint).y_m + h, -d / h, -radius * radius / (h2 * h)};
  }
  // The road as the piece has it, just inside its ends (kinks, where at()
  // gives the next piece's slope).
  const double inside = 1e-12 * std::max(1.0, std::abs(c.s));
  struct Point {
    double s, x, dx_ds;
    RoadSample r;
  };
  auto point = [&](double s) {
    Point q{s, 0.0, 0.0, road.at(std::clamp(s, c.lo + inside, c.hi - inside), hint)};
    q.x = s - radius * q.r.slope / std::sqrt(1.0 + q.r.slope * q.r.slope);
    q.dx_ds = offset_rate(q.r, radius);
    return q;
  };
  Point at = point(c.s);
  if (!(at.dx_ds > kCusp)) return p;
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  double below = std::numeric_limits<double>::quiet_NaN(), above = below;  // s with x(s) < x, > x
  bool converged = false;
  for (int iteration = 0; iteration < 100 && !converged; ++iteration) {
    // Converged where x(s) is x to rounding (dx/ds may be small near a cusp,
    // so the step itself can stay above the rounding of s).
    double ds = (x - at.x) / at.dx_ds;
    converged = std::abs(x - at.x) <= 4.0 * kEps * std::max(1.0, std::abs(x)) ||
                std::abs(ds) <= 4.0 * kEps * std::max(1.0, std::abs(at.s));
    if (converged) break;
    (at.x < x ? below : above) = at.s;
    const bool bracketed = !std::isnan(below) && !std::isnan(above);
    if (bracketed && !(at.s + ds > std::min(below, above) && at.s + ds < std::max(below, above)))
      ds = 0.5 * (below + above) - at.s;
    Point next{};
    for (int halving = 0;; ++halving) {
      if (halving > 60) return p;
      const double s = at.s + ds;
      if (s >= c.lo && s <= c.hi) {
        next = point(s);
        if (next.dx_ds > kCusp && (bracketed || (ds > 0.0 ? next.x > at.x : next.x < at.x))) break;
      }
      if (bracketed) return p;  // a fold inside the bracket
      ds *= 0.5;
    }
    if (!moves_forward(road, radius, c, at.s, next.s, hint, knots)) return p;
    at = next;
  }
  if (!converged) return p;
  return {true, at.s, at.r.y_m + radius / std::sqrt(1.0 + at.r.slope * at.r.slope), at.r.slope,
          at.r.curvature_per_m / at.dx_ds, at.dx_ds};
}

// The highest point at x of the forward stretches next to road abscissa s0
// on piece c: s0 itself if the offset moves forward there, else the first
// forward points below and above it (s0 lies on a dominated fold, or at a
// cusp). ok false if neither reaches x.
BranchPoint forward_branch_at(const Road& road, double radius, const NodeContact& c, double s0, double x,
                              std::size_t& hint, std::vector<double>& knots) {
  const double inside = 1e-12 * std::max(1.0, std::abs(s0));
  auto forward = [&](double s) {
    return s >= c.lo && s <= c.hi &&
           offset_rate(road.at(std::clamp(s, c.lo + inside, c.hi - inside), hint), radius) > kCusp;
  };
  BranchPoint best;
  auto consider = [&](double start) {
    NodeContact from = c;
    from.s = start;
    const BranchPoint b = branch_at(road, radius, from, x, hint, knots);
    if (b.ok && (!best.ok || b.y_m > best.y_m)) best = b;
  };
  if (forward(s0)) {
    consider(s0);
    return best;
  }
  for (const double side : {-1.0, 1.0})
    for (double step = 1e-7; step <= 2.0 * radius; step *= 2.0)
      if (forward(s0 + side * step)) {
        consider(s0 + side * step);
        break;
      }
  return best;
}

// The end of a branch's reach inside [lo, hi], by bisection on where it
// reaches: from `reaching`, where it does, toward `beyond`, where it does not.
double reach_end(const Road& road, double radius, const NodeContact& c, double reaching, double beyond,
                 std::size_t& hint, std::vector<double>& knots) {
  for (int it = 0; it < 48 && std::abs(beyond - reaching) > 1e-14 * std::max(1.0, std::abs(reaching)); ++it) {
    const double mid = 0.5 * (reaching + beyond);
    (branch_at(road, radius, c, mid, hint, knots).ok ? reaching : beyond) = mid;
  }
  return reaching;
}

}  // namespace


// The exact envelope at node x (the quintic fit's node values), from the
// candidate that won it. On a smooth piece the contact abscissa solves eq 17,
// x(s) = s - R f'/q = x: one Newton step from the candidate's (a secant's,
// within about 1e-8 m) leaves an error of order R f(3) ds^2, below rounding,
// and the road at the new abscissa is the evaluation's carried over that step
// by Taylor's series to f(3). A candidate further off (beyond 1e-9 m, as on a
// rough profile) is stepped with fresh evaluations first: 1.5 evaluations a
// node on the ISO roads. Then the height is eq 15's f + R/q,
// the slope the road's f', the curvature d(f')/dx = f''/(dx/ds) =
// f'' / (1 - R f''/q^3). On a kink's arc it is the circle of radius R about
// the corner. A candidate at a cusp of the offset curve (dx/ds near 0, the
// road's curvature radius R there) keeps its height and slope, with the
// curvature of dx/ds = 1e-6; so does one whose contact point would leave its
// piece of road (the node then lies where the piece's offset ends, at a kink).
// Those, and a Newton that does not settle, are solved again from the forward
// stretches next to the candidate (forward_branch_at): a candidate of a chord
// across a cusp lies on the dominated fold beyond it, and its circle's top
// was up to 4e-6 m below the envelope on the ISO road at a 2 mm grid. The
// contact is set to the root, for the corners (find_corner).
void polish_node(const Road& road, double radius, double x, NodeContact& c, std::size_t& hint, double& y,
                 double& slope, double& curvature) {
  if (c.arc) {
    const double d = x - c.s, h2 = radius * radius - d * d;
    if (!(h2 > 1e-12 * radius * radius)) return;  // an arc's vertical end never carries a node's maximum
    const double h = std::sqrt(h2);
    y = road.at(c.s, hint).y_m + h;
    slope = -d / h;
    curvature = -radius * radius / (h2 * h);
    return;
  }
  constexpr double kNear_m = 1e-9;
  // The candidate's own values are kept where no forward stretch reaches x.
  auto exactly = [&](double s0, double curvature_kept) {
    std::vector<double> knots;
    const BranchPoint b = forward_branch_at(road, radius, c, s0, x, hint, knots);
    if (!b.ok) {
      curvature = curvature_kept;
      return;
    }
    y = b.y_m;
    slope = b.slope;
    curvature = b.curvature_per_m;
    c.s = b.s;
    c.dx_ds = b.dx_ds;
  };
  // The road as the piece has it: its ends are kinks, where at() gives the
  // next piece's slope, so it is looked at just inside them.
  const double inside = 1e-12 * std::max(1.0, std::abs(c.s));
  double s = c.s;
  for (int iteration = 0;; ++iteration) {
    const RoadSample r = road.at(std::clamp(s, c.lo + inside, c.hi - inside), hint);
    const double iq = 1.0 / std::sqrt(1.0 + r.slope * r.slope);
    const double dx_ds = 1.0 - radius * r.curvature_per_m * iq * iq * iq;
    if (!(dx_ds > kCusp)) return exactly(s, r.curvature_per_m / kCusp);
    const double ds = (s - radius * r.slope * iq - x) / dx_ds;
    if (!(s - ds >= c.lo && s - ds <= c.hi)) return exactly(s, r.curvature_per_m / dx_ds);
    if (std::abs(ds) > kNear_m) {
      if (iteration < 4) {
        s -= ds;
        continue;
      }
      // Not converged (Newton hopping over a point where the road's
      // curvature jumps, at a C1 profile's knot).
      return exactly(c.s, r.curvature_per_m / dx_ds);
    }
    // The road at s - ds by Taylor's series to its third derivative (the
    // remainders f(4) ds^4/24, ds^3/6, ds^2/2: below rounding).
    const double f2 = r.curvature_per_m - ds * r.third_per_m2;
    const double f1 = r.slope - ds * (r.curvature_per_m - 0.5 * ds * r.third_per_m2);
    const double q1 = std::sqrt(1.0 + f1 * f1);
    y = r.y_m - ds * (r.slope - ds * (0.5 * r.curvature_per_m - ds * r.third_per_m2 / 6.0)) + radius / q1;
    slope = f1;
    curvature = f2 / (1.0 - radius * f2 / (q1 * q1 * q1));
    c.s = s - ds;
    c.dx_ds = dx_ds;
    return;
  }
}


void raise_node(const Road& road, double radius, double x, const NodeContact& neighbour, NodeContact& c, double& y,
                double& slope, double& curvature) {
  std::size_t hint = 0;
  std::vector<double> knots;
  const BranchPoint b = branch_at(road, radius, neighbour, x, hint, knots);
  if (!b.ok || !(b.y_m > y + 1e-12 * std::max(1.0, std::abs(y)))) return;
  y = b.y_m;
  slope = b.slope;
  curvature = b.curvature_per_m;
  c = neighbour;
  c.s = b.s;
  c.dx_ds = b.dx_ds;
}

std::optional<TrajectoryCorner> find_corner(const Road& road, double radius, std::size_t node, double x_a,
                                            double x_b, const NodeContact& a, const NodeContact& b) {
  std::size_t hint = 0;
  std::vector<double> knots;
  const BranchPoint a_at_b = branch_at(road, radius, a, x_b, hint, knots);
  // Node b on node a's branch: one smooth piece of envelope, no corner.
  if (a_at_b.ok && std::abs(a_at_b.s - b.s) <= 1e-9 * std::max(1.0, std::abs(b.s))) return std::nullopt;
  // Where both branches reach: [p, q] within the interval. They meet there
  // if a's is the higher at p and b's at q (a smooth transition, as onto a
  // convex kink's arc, leaves no common range, or no crossing).
  const BranchPoint b_at_a = branch_at(road, radius, b, x_a, hint, knots);
  const double p = b_at_a.ok ? x_a : reach_end(road, radius, b, x_b, x_a, hint, knots);
  const double q = a_at_b.ok ? x_b : reach_end(road, radius, a, x_a, x_b, hint, knots);
  if (!(p <= q)) return std::nullopt;
  auto gap = [&](double x, BranchPoint& on_a, BranchPoint& on_b) {
    on_a = branch_at(road, radius, a, x, hint, knots);
    on_b = branch_at(road, radius, b, x, hint, knots);
    return on_a.ok && on_b.ok ? on_a.y_m - on_b.y_m : std::numeric_limits<double>::quiet_NaN();
  };
  BranchPoint pa, pb, qa, qb;
  double lo = p, hi = q;
  double g_lo = gap(lo, pa, pb), g_hi = gap(hi, qa, qb);
  // Node a is the higher at its own x and node b at its own, to rounding.
  const double tie = 1e-12 * std::max(1.0, std::abs(pa.y_m));
  if (!(g_lo >= -tie) || !(g_hi <= tie)) return std::nullopt;
  // The crossing: Newton on the gap, whose slope is the slope jump, kept in
  // its bracket (bisection where a step would leave it).
  double x = g_lo - g_hi > 0.0 ? lo + (hi - lo) * g_lo / (g_lo - g_hi) : lo;
  BranchPoint on_a, on_b;
  for (int it = 0; it < 100; ++it) {
    const double g = gap(x, on_a, on_b);
    if (!std::isfinite(g)) return std::nullopt;
    if (g == 0.0) break;
    (g > 0.0 ? lo : hi) = x;
    const double dg = on_a.slope - on_b.slope;
    double next = dg < 0.0 ? x - g / dg : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (next == x || hi - lo <= 2.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(x))) break;
    x = next;
  }
  gap(x, on_a, on_b);
  if (!on_a.ok || !on_b.ok) return std::nullopt;
  // A valley of the envelope: its slope jumps up (the envelope is a
  // maximum); one of 1e-9 or less is no impact worth an event.
  if (!(on_b.slope - on_a.slope > 1e-9)) return std::nullopt;
  TrajectoryCorner c;
  c.node = node;
  c.x_m = x;
  c.y_m = on_a.y_m;
  c.slope_left = on_a.slope;
  c.curvature_left_per_m = on_a.curvature_per_m;
  c.slope_right = on_b.slope;
  c.curvature_right_per_m = on_b.curvature_per_m;
  c.contact_left_m = on_a.s;
  c.contact_right_m = on_b.s;
  return c;
}

}  // namespace trackride::envelope

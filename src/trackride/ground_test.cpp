// The band resting on the ground (ground.cpp, docs/MODEL.md s8b): its path
// against an independent dense construction, its load against the string's
// equilibrium, and its limits (flat ground, a straight slope, no tension).
#include "trackride/ground.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "trackride/geometry.hpp"
#include "trackride/trajectory.hpp"

namespace trackride {
namespace {

constexpr double kR = 0.335;  // the M113's road-wheel pin line

// The common tangent below two circles of radius kR (the paper's straight band).
void straight_band(const SpanEnd& a, const SpanEnd& b, Vec2& depart, Vec2& arrive) {
  const Vec2 e = (b.centre_m - a.centre_m).normalized();
  const Vec2 down{e.y(), -e.x()};
  depart = a.centre_m + a.radius_m * down;
  arrive = b.centre_m + b.radius_m * down;
}

// A wheel of radius kR standing on `road` at x: its centre on the road's
// dilation, touching the road below it along the normal.
SpanEnd wheel_on(const Road& road, double x) {
  const Trajectory t = Trajectory::build(road, kR, x - 0.01, x + 0.01, 1e-4);
  const TrajectorySample at = t.at(x);
  const Vec2 n = Vec2{-at.slope, 1.0}.normalized();
  const Vec2 centre{x, at.y_m};
  return SpanEnd{centre, kR, true, true, centre - kR * n};
}

// The taut string from circle a to circle b over `points` (x ascending) by
// gift wrapping, an algorithm independent of the monotone chain: from the
// rear circle, the first point is the one whose tangent line from the circle
// rises most; from each point, the next is the one ahead seen at the
// steepest angle, until the tangent to the front circle is steeper than all.
struct DenseBand {
  std::vector<Vec2> vertex;
  Vec2 depart_dir, arrive_dir;
};

// The band's direction leaving circle a toward q (on the circle: its tangent).
double tangent_angle(const SpanEnd& e) {
  const Vec2 t = perp(e.contact_m - e.centre_m);
  return std::atan2(t.y(), t.x());
}
double leave_angle(const SpanEnd& a, const Vec2& q) {
  if (a.touching && q == a.contact_m) return tangent_angle(a);
  const Vec2 d = q - a.centre_m;
  return std::atan2(d.y(), d.x()) + std::asin(a.radius_m / d.norm());
}
double arrive_angle(const SpanEnd& b, const Vec2& q) {
  if (b.touching && q == b.contact_m) return tangent_angle(b);
  const Vec2 d = b.centre_m - q;
  return std::atan2(d.y(), d.x()) - std::asin(b.radius_m / d.norm());
}

DenseBand dense_band(const SpanEnd& a, const SpanEnd& b, const std::vector<Vec2>& points) {
  DenseBand out;
  // The straight band's angle: no point above it means no contact.
  Vec2 depart, arrive;
  straight_band(a, b, depart, arrive);
  const double straight = std::atan2((arrive - depart).y(), (arrive - depart).x());
  std::size_t best = points.size();
  double best_angle = straight;
  for (std::size_t k = 0; k < points.size(); ++k)
    if ((points[k] == a.contact_m || (points[k] - a.centre_m).norm() > a.radius_m) &&
        leave_angle(a, points[k]) > best_angle) {
      best_angle = leave_angle(a, points[k]);
      best = k;
    }
  if (best == points.size()) return out;
  out.depart_dir = unit(best_angle);
  for (;;) {
    out.vertex.push_back(points[best]);
    const Vec2 v = points[best];
    double steepest = arrive_angle(b, v);
    std::size_t next = points.size();
    for (std::size_t k = best + 1; k < points.size(); ++k) {
      const Vec2 d = points[k] - v;
      const double angle = std::atan2(d.y(), d.x());
      // The front wheel's contact point only where the band turns down
      // over it onto the circle (else the chord to it cuts the circle).
      if (b.touching && points[k] == b.contact_m && angle < arrive_angle(b, points[k])) continue;
      if (angle > steepest) {
        steepest = angle;
        next = k;
      }
    }
    if (next == points.size()) {
      out.arrive_dir = unit(steepest);
      return out;
    }
    best = next;
  }
}

// The road under the span sampled like the band's nodes: on the road's grid
// of `spacing` strictly between the straight band's ends, between the
// wheels' contact points, which come first and last.
std::vector<Vec2> road_points(const Road& road, const SpanEnd& a, const SpanEnd& b, const Vec2& depart,
                              const Vec2& arrive, double spacing) {
  std::vector<Vec2> p;
  if (a.touching) p.push_back(a.contact_m);
  for (double k = std::floor(depart.x() / spacing) + 1.0; k * spacing < arrive.x(); k += 1.0) {
    const double x = k * spacing;
    if ((a.touching && x <= a.contact_m.x()) || (b.touching && x >= b.contact_m.x())) continue;
    p.push_back({x, road.at(x).y_m});
  }
  if (b.touching) p.push_back(b.contact_m);
  return p;
}

// Frictionless, per newton: the ground's force is the turn of the band from
// its first direction to its last, and its moment that of the two end pulls.
struct Resultant {
  Vec2 force;
  double moment;
};
Resultant resultant(const std::vector<Vec2>& vertex, const Vec2& first, const Vec2& last, const Vec2& about) {
  Resultant r{first - last, 0.0};
  for (std::size_t k = 0; k < vertex.size(); ++k) {
    const Vec2 in = k == 0 ? first : Vec2((vertex[k] - vertex[k - 1]).normalized());
    const Vec2 out = k + 1 == vertex.size() ? last : Vec2((vertex[k + 1] - vertex[k]).normalized());
    r.moment += cross(vertex[k] - about, in - out);
  }
  return r;
}

// A crest between two M113 road wheels 0.667 m apart on a 4 m sine of
// 0.05 m: the band lies on the crest. The nodes (2.5 cm) find the same
// string as gift wrapping over the same nodes to 1e-12, and the load of a
// string on the exact road (5000 points) to 2e-5 N per newton of tension in
// force and 2e-5 N m in moment: about 4 N at the M113's 2e5 N, where the
// crest carries 16 kN.
TEST(Ground, BandOnACrestAgreesWithGiftWrapping) {
  const SineRoad road(0.05, 0.25);
  for (const double centre : {1.0, 0.9, 1.2}) {  // crest at x = 1
    const SpanEnd a = wheel_on(road, centre - 0.3335), b = wheel_on(road, centre + 0.3335);
    Vec2 depart, arrive;
    straight_band(a, b, depart, arrive);
    SpanOnGround s;
    find_span_on_ground(road, a, b, depart, arrive, s);
    ASSERT_GT(s.count, 0) << centre;
    const DenseBand same = dense_band(a, b, road_points(road, a, b, depart, arrive, kGroundNodeSpacing_m));
    ASSERT_EQ(static_cast<int>(same.vertex.size()), s.count) << centre;
    for (int k = 0; k < s.count; ++k) EXPECT_NEAR((same.vertex[k] - s.vertex_m[k]).norm(), 0.0, 1e-12);
    EXPECT_NEAR((same.depart_dir - s.depart_dir).norm(), 0.0, 1e-12);
    EXPECT_NEAR((same.arrive_dir - s.arrive_dir).norm(), 0.0, 1e-12);
    // The circles are tangent to the band's end pieces, above them.
    EXPECT_NEAR(cross(s.depart_dir, a.centre_m - s.depart_m), a.radius_m, 1e-12);
    EXPECT_NEAR(cross(s.arrive_dir, b.centre_m - s.arrive_m), b.radius_m, 1e-12);
    // Against the string on the road itself.
    const DenseBand exact = dense_band(a, b, road_points(road, a, b, depart, arrive, (arrive.x() - depart.x()) / 5000.0));
    const Vec2 about{centre, 0.0};
    const std::vector<Vec2> vertex(s.vertex_m.begin(), s.vertex_m.begin() + s.count);
    const Resultant nodes_r = resultant(vertex, s.depart_dir, s.arrive_dir, about);
    const Resultant exact_r = resultant(exact.vertex, exact.depart_dir, exact.arrive_dir, about);
    EXPECT_GT(nodes_r.force.y(), 0.07);  // the crest turns the band by about 0.08 rad
    EXPECT_NEAR((nodes_r.force - exact_r.force).norm(), 0.0, 2e-5) << centre;
    EXPECT_NEAR(nodes_r.moment, exact_r.moment, 2e-5) << centre;
    // Every point of the road lies on or below the band.
    for (const Vec2& p : road_points(road, a, b, depart, arrive, 2000)) {
      double above = -HUGE_VAL;
      for (int k = 0; k + 1 < s.count; ++k)
        if (p.x() >= s.vertex_m[k].x() && p.x() <= s.vertex_m[k + 1].x()) {
          above = cross(s.vertex_m[k + 1] - s.vertex_m[k], p - s.vertex_m[k]) / s.piece_m[k + 1];
        }
      EXPECT_LT(above, 1e-5);  // the road's sag between nodes 2.5 cm apart, 4 m waves
    }
  }
}

// The string's equilibrium, with friction: the ground's force and moment are
// exactly the pulls at its two ends, T at the rear circle and rho T at the
// front one; rho follows the capstan law exp(-phi turn) to second order in
// the nodes' turns.
TEST(Ground, LoadBalancesTheEndPulls) {
  const SineRoad road(0.05, 0.25);
  const SpanEnd a = wheel_on(road, 0.7), b = wheel_on(road, 1.3);
  Vec2 depart, arrive;
  straight_band(a, b, depart, arrive);
  SpanOnGround s;
  find_span_on_ground(road, a, b, depart, arrive, s);
  ASSERT_GT(s.count, 5);
  const Vec2 about{0.3, -0.2};
  for (const double phi : {0.0, 0.3, -0.5}) {
    SpanGroundLoad load;
    span_ground_load(s, phi, 0.1, about, load);
    EXPECT_EQ(load.phi, phi);  // no node turns enough to be held
    const Vec2 ends = s.depart_dir - load.rho * s.arrive_dir;
    EXPECT_NEAR((load.force_per_N - ends).norm(), 0.0, 1e-14);
    const double end_moment = cross(s.depart_m - about, s.depart_dir) - load.rho * cross(s.arrive_m - about, s.arrive_dir);
    EXPECT_NEAR(load.moment_per_N_m, end_moment, 1e-14);
    const double turn = std::atan2(cross(s.arrive_dir, s.depart_dir), s.arrive_dir.dot(s.depart_dir));
    EXPECT_NEAR(load.rho, std::exp(-phi * turn), 1e-5);
    if (phi == 0.0) {
      EXPECT_EQ(load.rho, 1.0);
      EXPECT_NEAR(load.normal_per_N, 2.0 * std::sin(0.5 * turn), 1e-4);  // the turn, as a normal force
    }
    // The weight of the span in eq 13: its length at the tensions along it.
    EXPECT_NEAR(load.weighted_length_m, s.length_m(), std::abs(1.0 - load.rho) * s.length_m() + 1e-15);
  }
  // A friction that would take a node's factor below the hold is held.
  SpanGroundLoad held;
  span_ground_load(s, 1e3, 0.1, about, held);
  EXPECT_LT(held.phi, 1e3);
  EXPECT_GT(held.rho, 0.0);
}

// The limits where the band is straight: flat ground under a span whose
// wheels stand on it (round-off must not make contacts), a uniform slope, a
// valley between the wheels, circles that overlap so that no span is left.
TEST(Ground, NoContactWhereTheStraightBandIsAlreadyTaut) {
  const FlatRoad flat(0.0);
  SpanOnGround s;
  Vec2 depart, arrive;
  for (const double x : {0.0, 1e3, -7.3}) {
    const SpanEnd a{{x, kR}, kR, true, true, {x, 0.0}}, b{{x + 0.667, kR}, kR, true, true, {x + 0.667, 0.0}};
    straight_band(a, b, depart, arrive);
    find_span_on_ground(flat, a, b, depart, arrive, s);
    EXPECT_EQ(s.count, 0) << x;
  }
  // Wheels pressed 1 cm into flat ground: the ground between them is
  // pressed in to the line between the band's ends, so that the straight
  // band rests on nothing.
  {
    const SpanEnd a{{0.0, kR - 0.01}, kR, true, true, {0.0, -0.01}}, b{{0.667, kR - 0.01}, kR, true, true, {0.667, -0.01}};
    straight_band(a, b, depart, arrive);
    find_span_on_ground(flat, a, b, depart, arrive, s);
    EXPECT_EQ(s.count, 0);
  }
  // Beside a wheel pressed in by 1 cm, one that stands on the ground: the
  // band passes between that wheel and the ground at its contact point,
  // which the straight band would pass below, and turns onto the wheel
  // there by the band's slope, 0.01 / 0.667.
  {
    const SpanEnd a{{0.0, kR - 0.01}, kR, true, true, {0.0, -0.01}}, b{{0.667, kR}, kR, true, true, {0.667, 0.0}};
    straight_band(a, b, depart, arrive);
    find_span_on_ground(flat, a, b, depart, arrive, s);
    ASSERT_EQ(s.count, 1);
    EXPECT_EQ(s.vertex_m[0], b.contact_m);
    SpanGroundLoad load;
    span_ground_load(s, 0.0, 0.1, Vec2{0, 0}, load);
    EXPECT_NEAR(load.force_per_N.y(), 0.01 / 0.667, 2e-4);
  }
  const ProfileRoad slope({-10.0, 10.0}, {-1.0, 1.0}, ProfileRoad::Interpolation::kLinear);
  {
    const SpanEnd a = wheel_on(slope, 0.0), b = wheel_on(slope, 0.667);
    straight_band(a, b, depart, arrive);
    find_span_on_ground(slope, a, b, depart, arrive, s);
    EXPECT_EQ(s.count, 0);
  }
  const SineRoad sine(0.05, 0.25);
  {
    const SpanEnd a = wheel_on(sine, 3.0 - 0.3335), b = wheel_on(sine, 3.0 + 0.3335);  // trough at x = 3
    straight_band(a, b, depart, arrive);
    find_span_on_ground(sine, a, b, depart, arrive, s);
    EXPECT_EQ(s.count, 0);
  }
  {
    const SpanEnd a{{0.0, kR}, kR, true}, b{{0.0, kR + 1.0}, kR, true};  // a span that runs up, not forward
    find_span_on_ground(sine, a, b, a.centre_m + Vec2{kR, 0.0}, b.centre_m + Vec2{kR, 0.0}, s);
    EXPECT_EQ(s.count, 0);
  }
}

// The run to a raised sprocket meets an obstacle the front wheel has not
// reached: a 0.4 m half-round under the span from a wheel on flat ground to
// a circle 0.85 m up, which the straight band would cut by 4 cm. The band
// rests on its top, and the force it takes from it points up and back,
// against the obstacle.
TEST(Ground, TheRunToTheSprocketRestsOnAnObstacle) {
  const HalfRoundRoad road(0.4, 0.9);
  const SpanEnd wheel{{0.0, kR}, kR, true, true, {0.0, 0.0}}, sprocket{{1.6, 0.85}, 0.25, false};
  const Vec2 d = sprocket.centre_m - wheel.centre_m;
  const double c = (kR - 0.25) / d.norm();
  const Vec2 e = d.normalized(), right{e.y(), -e.x()};
  const Vec2 m = c * e + std::sqrt(1.0 - c * c) * right;
  SpanOnGround s;
  find_span_on_ground(road, wheel, sprocket, wheel.centre_m + kR * m, sprocket.centre_m + 0.25 * m, s);
  ASSERT_GT(s.count, 0);
  for (int k = 0; k < s.count; ++k) {
    EXPECT_NEAR(s.vertex_m[k].y(), road.at(s.vertex_m[k].x()).y_m, 1e-15);
    EXPECT_GT(s.vertex_m[k].y(), 0.3);  // on the top of the half-round
  }
  SpanGroundLoad load;
  span_ground_load(s, 0.0, 0.1, Vec2{0, 0}, load);
  EXPECT_GT(load.force_per_N.y(), 0.1);
  EXPECT_LT(load.force_per_N.x(), 0.0);
}

}  // namespace
}  // namespace trackride

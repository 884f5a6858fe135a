#include "trackride/ground.hpp"

#include <algorithm>
#include <cmath>

#include "trackride/geometry.hpp"

namespace trackride {

double SpanOnGround::length_m() const {
  double sum = 0.0;
  for (int k = 0; k <= count; ++k) sum += piece_m[k];
  return sum;
}

namespace {

// The direction u of a tangent of length L between point `from` and point
// `to`, one of them the centre of a circle of radius r and the other outside
// it: with d = to - from, u = (L d + turn r k x d) / |d|^2, L^2 = |d|^2 - r^2.
// False when the point is inside the circle.
bool tangent_direction(const Vec2& from, const Vec2& to, double r, double turn, Vec2& u, double& length) {
  const Vec2 d = to - from;
  const double d2 = d.squaredNorm();
  const double l2 = d2 - r * r;
  if (!(l2 > 0.0)) return false;
  length = std::sqrt(l2);
  u = (length * d + turn * r * perp(d)) / d2;
  return true;
}

// The band leaving circle (c, r) on the tangent through q, the circle on its
// left (it runs forward below the circle); the tangent point is q - L u.
bool leave_toward(const Vec2& c, double r, const Vec2& q, Vec2& u, double& length) {
  return tangent_direction(c, q, r, 1.0, u, length);
}

// The band arriving at circle (c, r) on the tangent from q, the circle on its
// left; the tangent point is q + L u.
bool arrive_from(const Vec2& c, double r, const Vec2& q, Vec2& u, double& length) {
  return tangent_direction(q, c, r, -1.0, u, length);
}

}  // namespace

void find_span_on_ground(const Road& road, const SpanEnd& rear, const SpanEnd& front, const Vec2& depart_m,
                         const Vec2& arrive_m, SpanOnGround& out) {
  out.count = 0;
  const Vec2 chord = arrive_m - depart_m;
  if (!(chord.x() > 0.0)) return;
  // The road's grid nodes strictly between the ends, every `stride`-th one
  // where the span holds more than the arrays do.
  const int stride = 1 + static_cast<int>(chord.x() / (kGroundNodeSpacing_m * (kMaxGroundNodes - 2)));
  const double spacing = stride * kGroundNodeSpacing_m;
  const double first_index = std::floor(depart_m.x() / spacing) + 1.0;
  const int nodes = std::clamp(static_cast<int>(std::ceil(arrive_m.x() / spacing) - first_index), 0,
                               kMaxGroundNodes - 2);
  // The nodes the band may rest on: the road under each, where it rises above
  // the straight band and lies outside both circles, between the wheels'
  // own contact points where they stand on the ground.
  std::array<Vec2, kMaxGroundNodes> above;
  std::array<double, kMaxGroundNodes> height;
  road.heights_m(first_index * spacing, spacing, nodes, height.data());
  int n_above = 0;
  // A contact point counts where it rises above the straight band (the
  // wheel's circle meets the road beyond the band's tangent point).
  auto rises = [&](const Vec2& q) {
    const double s = (q.x() - depart_m.x()) / chord.x();
    return s > 0.0 && s < 1.0 && q.y() - (depart_m.y() + s * chord.y()) > kGroundTolerance_m;
  };
  auto depth = [&](const SpanEnd& end, const Vec2& band_end) {
    return end.presses_ground ? std::max(0.0, road.at(band_end.x()).y_m - band_end.y()) : 0.0;
  };
  const double rear_depth = depth(rear, depart_m), front_depth = depth(front, arrive_m);
  // A wheel standing on the road holds the band against it at its contact
  // point; one pressed into it has pressed the ground in to the band.
  const bool rear_first = rear.touching && !(rear_depth > kGroundTolerance_m) && rises(rear.contact_m);
  const bool front_last = front.touching && !(front_depth > kGroundTolerance_m) && rises(front.contact_m);
  if (rear_first) above[n_above++] = rear.contact_m;
  for (int j = 1; j <= nodes; ++j) {
    const double s = ((first_index + (j - 1)) * spacing - depart_m.x()) / chord.x();
    const Vec2 on_chord = depart_m + s * chord;
    const double y = height[j - 1] - ((1.0 - s) * rear_depth + s * front_depth);
    if (!(y - on_chord.y() > kGroundTolerance_m)) continue;
    const Vec2 q{on_chord.x(), y};
    if ((q - rear.centre_m).squaredNorm() <= rear.radius_m * rear.radius_m ||
        (q - front.centre_m).squaredNorm() <= front.radius_m * front.radius_m ||
        (rear_first && q.x() <= rear.contact_m.x()) || (front_last && q.x() >= front.contact_m.x()))
      continue;
    above[n_above++] = q;
  }
  if (front_last) above[n_above++] = front.contact_m;
  if (n_above == 0) return;
  // The circles' tangents at their contact points.
  const Vec2 rear_along = perp(rear.contact_m - rear.centre_m) / rear.radius_m;
  const Vec2 front_along = perp(front.contact_m - front.centre_m) / front.radius_m;
  // Upper hull (Andrew's monotone chain), the rear circle before the first
  // node and the front circle after the last: a node is dropped when it lies
  // on or below the band's line from the element before it to the next one
  // (the rear contact point when the next node is above the circle's
  // tangent there: the band leaves the circle further on).
  std::array<Vec2, kMaxGroundNodes>& hull = out.vertex_m;
  int h = 0;
  Vec2 u;
  double length;
  for (int k = 0; k < n_above; ++k) {
    const Vec2& q = above[k];
    while (h > 0) {
      const Vec2& v = hull[h - 1];
      bool below;
      if (h > 1)
        below = cross(v - hull[h - 2], q - hull[h - 2]) >= 0.0;
      else if (rear_first)
        below = cross(rear_along, q - v) > 0.0;
      else
        below = leave_toward(rear.centre_m, rear.radius_m, q, u, length) && cross(u, v - q) <= 0.0;
      if (!below) break;
      --h;
    }
    hull[h++] = q;
  }
  // The front contact point is kept where the band turns down onto the
  // circle's tangent there; other last nodes where the front circle's
  // tangent from the node before passes above them.
  for (;;) {
    if (h == 0) return;
    const Vec2& v = hull[h - 1];
    const bool is_contact = front_last && v == front.contact_m;
    if (is_contact) {
      if (h > 1 && cross(v - hull[h - 2], front_along) > 0.0) {
        --h;
        continue;
      }
      break;
    }
    if (h > 1 && arrive_from(front.centre_m, front.radius_m, hull[h - 2], u, length) &&
        cross(u, v - hull[h - 2]) <= 0.0) {
      --h;
      continue;
    }
    break;
  }
  const bool first_is_contact = rear_first && hull[0] == rear.contact_m;
  const bool last_is_contact = front_last && hull[h - 1] == front.contact_m;
  // The band's ends on the circles and its pieces.
  if (first_is_contact) {
    out.depart_dir = rear_along;
    out.piece_m[0] = 0.0;
  } else if (!leave_toward(rear.centre_m, rear.radius_m, hull[0], out.depart_dir, out.piece_m[0])) {
    return;
  }
  if (last_is_contact) {
    out.arrive_dir = front_along;
    out.piece_m[h] = 0.0;
  } else if (!arrive_from(front.centre_m, front.radius_m, hull[h - 1], out.arrive_dir, out.piece_m[h])) {
    return;
  }
  out.depart_m = hull[0] - out.piece_m[0] * out.depart_dir;
  out.arrive_m = hull[h - 1] + out.piece_m[h] * out.arrive_dir;
  for (int k = 1; k < h; ++k) out.piece_m[k] = (hull[k] - hull[k - 1]).norm();
  out.count = h;
}

void span_ground_load(const SpanOnGround& s, double phi, double hold, const Vec2& about, SpanGroundLoad& out) {
  out = SpanGroundLoad{};
  if (s.count == 0) return;
  // The band's unit directions: in[k] into node k, in[k + 1] out of it.
  std::array<Vec2, kMaxGroundNodes + 1> dir;
  dir[0] = s.depart_dir;
  for (int k = 1; k < s.count; ++k) dir[k] = (s.vertex_m[k] - s.vertex_m[k - 1]) / s.piece_m[k];
  dir[s.count] = s.arrive_dir;
  // At a node turning a into b, the bisector t = (a + b) / |a + b| gives
  // a . t = b . t = cos(beta) and a . n = -b . n = sin(beta), n = k x t, so
  // that tan(beta) = -(a x b) / (1 + a . b) and tau = (1 - phi tan) / (1 +
  // phi tan). Hold phi where a factor would fall below `hold` cos(beta):
  // |phi| tan(beta) <= 1 - hold at the sharpest node.
  std::array<double, kMaxGroundNodes> tan_beta;
  double sharpest = 0.0;
  for (int k = 0; k < s.count; ++k) {
    tan_beta[k] = -cross(dir[k], dir[k + 1]) / (1.0 + dir[k].dot(dir[k + 1]));
    sharpest = std::max(sharpest, tan_beta[k]);
  }
  const double bound = sharpest > 0.0 ? (1.0 - hold) / sharpest : HUGE_VAL;
  out.phi = std::clamp(phi, -bound, bound);
  // Walk the span: the tension per newton leaving the rear circle is pi;
  // node k takes R = pi (a - tau b) from the ground, whose normal part is
  // pi sin(beta) (1 + tau), and passes on pi tau (eq 3 at a node).
  double pi = 1.0;
  out.weighted_length_m = s.piece_m[0];
  for (int k = 0; k < s.count; ++k) {
    const double tau = (1.0 - out.phi * tan_beta[k]) / (1.0 + out.phi * tan_beta[k]);
    const Vec2 f = pi * (dir[k] - tau * dir[k + 1]);
    out.force_per_N += f;
    out.moment_per_N_m += cross(s.vertex_m[k] - about, f);
    out.normal_per_N += pi * (1.0 + tau) * tan_beta[k] / std::sqrt(1.0 + tan_beta[k] * tan_beta[k]);
    pi *= tau;
    out.weighted_length_m += pi * s.piece_m[k + 1];
  }
  out.rho = pi;
}

}  // namespace trackride

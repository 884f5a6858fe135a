#include "trackride/band.hpp"

#include <cmath>
#include <numbers>

#include "trackride/geometry.hpp"

namespace trackride {

void BandPath::resize(std::size_t circles) {
  depart_m.resize(circles);
  arrive_m.resize(circles);
  direction.resize(circles);
  normal.resize(circles);
  arrive_direction.resize(circles);
  arrive_normal.resize(circles);
  span_m.resize(circles);
  wrap_rad.resize(circles);
  segment_m.resize(circles);
}

void set_end_circles(const VehicleParams& v, std::vector<Circle>& circles) {
  const Circle sprocket{v.p_CS_C, v.sprocket_radius_m}, idler{v.p_CI_C, v.idler_radius_m};
  circles.front() = v.sprocket_at_front ? idler : sprocket;
  circles.back() = v.sprocket_at_front ? sprocket : idler;
}

namespace {

constexpr double kPi = std::numbers::pi;

// The angle of the unit vector (c, s), for the small turns at road wheels:
// 2 atan(t) with t = tan(angle / 2) = s / (1 + c), by its Taylor series,
// whose truncation after t^23 is below 1e-18 relative for |t| <= 0.2 (|angle|
// <= 0.39 rad). Larger turns go to std::atan2. Either way the result is the
// angle to rounding: this only skips atan2's general argument reduction.
double turn_angle(double s, double c) {
  if (c > 0.0) {
    const double t = s / (1.0 + c);
    if (std::abs(t) <= 0.2) {
      const double z = t * t;
      double series = 1.0 / 23.0;
      for (int k = 10; k >= 0; --k) series = 1.0 / (2 * k + 1) - z * series;
      return 2.0 * t * series;
    }
  }
  return std::atan2(s, c);
}

// Sprocket and idler wrap near pi: taken in [-pi/2, 3pi/2).
double end_wrap(double s, double c) {
  const double wrap = std::atan2(s, c);
  return wrap < -0.5 * kPi ? wrap + 2.0 * kPi : wrap;
}

}  // namespace

bool compute_band_path(const std::vector<Circle>& circles, BandPath& path) {
  const std::size_t k_count = circles.size();
  path.resize(k_count);
  // Neighbours round the loop without `%`: an integer division each, which
  // the loads of the next circle waited on.
  auto next_of = [k_count](std::size_t k) { return k + 1 == k_count ? 0 : k + 1; };
  for (std::size_t j = 0; j < k_count; ++j) {
    const Circle& a = circles[j];
    const Circle& b = circles[next_of(j)];
    const Vec2 d = b.centre_m - a.centre_m;
    const double dist = d.norm();
    const double inv_dist = 1.0 / dist;
    const double cos_beta = (a.radius_m - b.radius_m) * inv_dist;
    if (!(std::abs(cos_beta) < 1.0)) return false;
    // Equal radii (road wheel to road wheel): beta = pi/2 without a sqrt.
    const double sin_beta = cos_beta == 0.0 ? 1.0 : std::sqrt(1.0 - cos_beta * cos_beta);
    // Outward normal m of the tangent, on the right of the travel direction:
    // m . d = r_a - r_b keeps both tangent points on the same line.
    const Vec2 e = d * inv_dist;
    const Vec2 right{e.y(), -e.x()};
    const Vec2 m = cos_beta * e + sin_beta * right;
    path.normal[j] = m;
    path.depart_m[j] = a.centre_m + a.radius_m * m;
    path.arrive_m[j] = b.centre_m + b.radius_m * m;
    path.span_m[j] = dist * sin_beta;
    // arrive - depart = d - (r_a - r_b) m = |d| sin(beta) (sin(beta) e - cos(beta) right).
    path.direction[j] = sin_beta * e - cos_beta * right;
    path.arrive_direction[j] = path.direction[j];
    path.arrive_normal[j] = m;
  }
  finish_band_path(circles, path);
  return true;
}

void finish_band_path(const std::vector<Circle>& circles, BandPath& path) {
  const std::size_t k_count = circles.size();
  auto next_of = [k_count](std::size_t k) { return k + 1 == k_count ? 0 : k + 1; };
  auto previous_of = [k_count](std::size_t k) { return k == 0 ? k_count - 1 : k - 1; };
  // The wrap on circle k turns its incoming span's normal into its outgoing
  // one. The turns of a loop sum to 2 pi, which gives the last circle's wrap
  // without an atan2 whenever that closure lands in its range (in range, it
  // can differ from the atan2 only by a multiple of 2 pi, so it is the same).
  // The wrap on circle k by `angle`(sin, cos) of its normals' turn.
  auto wrap_on = [&](std::size_t k, auto angle) {
    const Vec2& m_in = path.arrive_normal[previous_of(k)];
    const Vec2& m_out = path.normal[k];
    return angle(cross(m_in, m_out), m_in.dot(m_out));
  };
  double turned = 0.0;
  for (std::size_t k = 0; k + 1 < k_count; ++k) {
    path.wrap_rad[k] = k == 0 ? wrap_on(k, end_wrap) : wrap_on(k, turn_angle);
    turned += path.wrap_rad[k];
  }
  // A span resting on the ground turns the band between its circles, and
  // the circles' turns no longer make up 2 pi alone.
  bool straight = true;
  for (std::size_t j = 0; j < k_count; ++j) straight = straight && path.arrive_normal[j] == path.normal[j];
  double& last = path.wrap_rad[k_count - 1];
  last = 2.0 * kPi - turned;
  if (!straight || !(last >= -0.5 * kPi && last <= 1.5 * kPi)) last = wrap_on(k_count - 1, end_wrap);
  path.total_m = 0.0;
  for (std::size_t k = 0; k < k_count; ++k) path.total_m += path.span_m[k] + circles[k].radius_m * path.wrap_rad[k];
  for (std::size_t j = 0; j < k_count; ++j) {
    const std::size_t next = next_of(j);
    path.segment_m[j] = path.span_m[j] + 0.5 * (circles[j].radius_m * path.wrap_rad[j] +
                                                circles[next].radius_m * path.wrap_rad[next]);
  }
}

}  // namespace trackride

#include "trackride/band.hpp"

#include <cmath>
#include <numbers>

#include "trackride/geometry.hpp"

namespace trackride {

void BandPath::resize(std::size_t circles) {
  depart_m.resize(circles);
  arrive_m.resize(circles);
  direction.resize(circles);
  span_m.resize(circles);
  wrap_rad.resize(circles);
  segment_m.resize(circles);
}

void set_end_circles(const VehicleParams& v, std::vector<Circle>& circles) {
  const Circle sprocket{v.p_CS_C, v.sprocket_radius_m}, idler{v.p_CI_C, v.idler_radius_m};
  circles.front() = v.sprocket_at_front ? idler : sprocket;
  circles.back() = v.sprocket_at_front ? sprocket : idler;
}

bool compute_band_path(const std::vector<Circle>& circles, BandPath& path) {
  const std::size_t k_count = circles.size();
  path.resize(k_count);
  for (std::size_t j = 0; j < k_count; ++j) {
    const Circle& a = circles[j];
    const Circle& b = circles[(j + 1) % k_count];
    const Vec2 d = b.centre_m - a.centre_m;
    const double dist = d.norm();
    const double cos_beta = (a.radius_m - b.radius_m) / dist;
    if (!(std::abs(cos_beta) < 1.0)) return false;
    // Outward normal m of the tangent, on the right of the travel direction:
    // m . d = r_a - r_b keeps both tangent points on the same line.
    const Vec2 e = d / dist;
    const Vec2 right{e.y(), -e.x()};
    const Vec2 m = cos_beta * e + std::sqrt(1.0 - cos_beta * cos_beta) * right;
    path.depart_m[j] = a.centre_m + a.radius_m * m;
    path.arrive_m[j] = b.centre_m + b.radius_m * m;
    path.span_m[j] = dist * std::sqrt(1.0 - cos_beta * cos_beta);
    path.direction[j] = (path.arrive_m[j] - path.depart_m[j]) / path.span_m[j];
  }
  path.total_m = 0.0;
  for (std::size_t k = 0; k < k_count; ++k) {
    const std::size_t in = (k + k_count - 1) % k_count;
    const Circle& c = circles[k];
    const Vec2 m_in = (path.arrive_m[in] - c.centre_m) / c.radius_m;
    const Vec2 m_out = (path.depart_m[k] - c.centre_m) / c.radius_m;
    double wrap = std::atan2(cross(m_in, m_out), m_in.dot(m_out));
    const bool end_wheel = k == 0 || k + 1 == k_count;  // sprocket or idler: wraps near pi
    if (end_wheel && wrap < -0.5 * std::numbers::pi) wrap += 2.0 * std::numbers::pi;
    path.wrap_rad[k] = wrap;
    path.total_m += path.span_m[k] + c.radius_m * wrap;
  }
  for (std::size_t j = 0; j < k_count; ++j) {
    const std::size_t next = (j + 1) % k_count;
    path.segment_m[j] = path.span_m[j] + 0.5 * (circles[j].radius_m * path.wrap_rad[j] +
                                                circles[next].radius_m * path.wrap_rad[next]);
  }
  return true;
}

}  // namespace trackride

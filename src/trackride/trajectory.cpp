#include "trackride/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "trackride/output.hpp"

namespace trackride {
namespace {

// A point of the offset curve (eq 15): the centre of a wheel touching the
// road at abscissa s, with the road's height there, and dx/ds of the centre.
// Where dx/ds < 0 (a concave bend sharper than the wheel) the point is a
// local minimum in s of f(s) + sqrt(R^2 - (s - x)^2), the height a wheel
// centred at x would have touching there: such points never carry the
// envelope (eq 16 keeps the maximum), so they are skipped.
struct Centre {
  double x, y, s, road_y, road_slope, dx_ds;
  bool backward() const { return dx_ds < 0.0; }
};

double distance2(const Centre& a, const Centre& b) {
  return (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
}

// Eq 15: centre of a wheel touching the road at abscissa s, given f, f', f''.
Centre offset_centre(double s, const RoadSample& r, double radius) {
  const double q = 1.0 / std::sqrt(1.0 + r.slope * r.slope);
  return {s - radius * r.slope * q, r.y_m + radius * q, s, r.y_m, r.slope,
          1.0 - radius * r.curvature_per_m * q * q * q};
}

// Max-rasterises the offset curve onto the grid (eq 16's max over branches).
// Every candidate height is the top of the circle of radius R about a road
// point, y = f(s) + sqrt(R^2 - (x - s)^2), a lower bound of the envelope.
// Between two consecutive offset points the road point is found by a secant
// in s and its height by the cubic Hermite through the two samples (exact
// where the road is one cubic between them), so the candidate on the
// maximising branch is within about 1e-12 m of the envelope at ds = 1 mm.
class Rasteriser {
 public:
  Rasteriser(double radius, double x_begin, double step, std::size_t n)
      : radius_(radius), x_begin_(x_begin), step_(step), inv_step_(1.0 / step),
        y_(n, -std::numeric_limits<double>::infinity()), slope_(n, 0.0) {}

  // Chord of a smooth piece of the road between offset points a and b.
  void chord(const Centre& a, const Centre& b) {
    std::size_t j0, j1;
    if (!cover(a.x, b.x, j0, j1)) return;
    const double dx = b.x - a.x;
    const double inv_dx = dx != 0.0 ? 1.0 / dx : 0.0;
    const double h = b.s - a.s;
    for (std::size_t j = j0; j <= j1; ++j) {
      const double x = node_x(j);
      const double t = dx != 0.0 ? (x - a.x) * inv_dx : 0.5;
      const double t2 = t * t, t3 = t2 * t;
      const double f = (2 * t3 - 3 * t2 + 1) * a.road_y + (t3 - 2 * t2 + t) * h * a.road_slope +
                       (-2 * t3 + 3 * t2) * b.road_y + (t3 - t2) * h * b.road_slope;
      const double fp = ((6 * t2 - 6 * t) * (a.road_y - b.road_y)) / h +
                        (3 * t2 - 4 * t + 1) * a.road_slope + (3 * t2 - 2 * t) * b.road_slope;
      offer(j, x, a.s + t * h, f, fp);
    }
  }

  // Arc of the circle about a kink at (s, road_y), between centres a and b.
  void arc(const Centre& a, const Centre& b) {
    std::size_t j0, j1;
    if (!cover(a.x, b.x, j0, j1)) return;
    for (std::size_t j = j0; j <= j1; ++j) {
      const double x = node_x(j);
      const double h = std::sqrt(std::max(radius_ * radius_ - (x - a.s) * (x - a.s), 0.0));
      offer(j, x, a.s, a.road_y, h > 0.0 ? (a.s - x) / h : 0.0);
    }
  }

  std::vector<double>& y() { return y_; }
  std::vector<double>& slope() { return slope_; }

 private:
  double node_x(std::size_t j) const { return x_begin_ + static_cast<double>(j) * step_; }

  // Grid nodes j0..j1 with x in [min(xa, xb), max(xa, xb)]; false if none.
  // Integer rounding instead of ceil/floor (library calls on baseline x86-64).
  bool cover(double xa, double xb, std::size_t& j0, std::size_t& j1) const {
    const double u_lo = (std::min(xa, xb) - x_begin_) * inv_step_;
    const double u_hi = (std::max(xa, xb) - x_begin_) * inv_step_;
    const double last = static_cast<double>(y_.size() - 1);
    if (u_hi < 0.0 || u_lo > last) return false;
    std::size_t lo = 0;
    if (u_lo > 0.0) {
      lo = static_cast<std::size_t>(u_lo);
      if (static_cast<double>(lo) < u_lo) ++lo;  // ceil
    }
    const std::size_t hi = u_hi >= last ? y_.size() - 1 : static_cast<std::size_t>(u_hi);  // floor
    if (lo > hi) return false;
    j0 = lo;
    j1 = hi;
    return true;
  }

  // Candidate: circle about road point (s, road_y) at node x, with the
  // envelope slope there (the road slope at the contact point).
  void offer(std::size_t j, double x, double s, double road_y, double slope) {
    const double d = x - s;
    const double y = road_y + std::sqrt(std::max(radius_ * radius_ - d * d, 0.0));
    if (y > y_[j]) {
      y_[j] = y;
      slope_[j] = slope;
    }
  }

  double radius_, x_begin_, step_, inv_step_;
  std::vector<double> y_, slope_;
};

// The road is sampled every two grid steps; a chord longer than four grid
// steps is bisected (where the road bends sharply, e.g. a fitted step, the
// offset point sweeps an arc of radius R between samples). Both factors are
// the largest for which the brute-force tests still hold to 1e-9 m.
constexpr double kSampleSteps = 2.0;
constexpr double kLongChord = 4.0;

// The chord from `from` to `to`, bisected in s until consecutive centres are
// at most kLongChord grid steps apart; chords on a dominated fold (both ends,
// and the midpoint of a long one, moving backwards) are skipped.
void refine_chord(const Road& road, const Centre& from, const Centre& to, double radius,
                  double step, int depth, std::size_t& hint, Rasteriser& raster) {
  const bool long_chord = distance2(from, to) > kLongChord * kLongChord * step * step;
  if (!long_chord && from.backward() && to.backward()) return;
  if (depth < 48 && long_chord) {
    const double mid = 0.5 * (from.s + to.s);
    const Centre cm = offset_centre(mid, road.at(mid, hint), radius);
    if (from.backward() && cm.backward() && to.backward()) return;
    refine_chord(road, from, cm, radius, step, depth + 1, hint, raster);
    refine_chord(road, cm, to, radius, step, depth + 1, hint, raster);
    return;
  }
  raster.chord(from, to);
}

// Offset curve of one smooth piece [a, b] of the road.
void rasterise_piece(const Road& road, double a, double b, double radius, double step,
                     Rasteriser& raster) {
  const auto pieces =
      static_cast<std::size_t>(std::max(1.0, std::ceil((b - a) / (kSampleSteps * step))));
  const double ds = (b - a) / static_cast<double>(pieces);
  std::size_t hint = 0;
  Centre prev = offset_centre(a, road.at(a, hint), radius);
  for (std::size_t k = 1; k <= pieces; ++k) {
    const double s1 = k == pieces ? b : a + static_cast<double>(k) * ds;
    RoadSample r1 = road.at(s1, hint);
    if (k == pieces) r1.slope = road.slope_left(b);
    const Centre next = offset_centre(s1, r1, radius);
    refine_chord(road, prev, next, radius, step, 0, hint, raster);
    prev = next;
  }
}

// At a slope discontinuity the wheel pivots about the corner: centres on the
// circle of radius R about it, between the two one-sided normals.
void rasterise_kink(const Road& road, double xk, double radius, double step,
                    Rasteriser& raster) {
  const double y = road.at(xk).y_m;
  const double phi_l = normal_angle_rad(road.slope_left(xk));
  const double phi_r = normal_angle_rad(road.at(xk).slope);
  const auto n = static_cast<std::size_t>(
      std::max(1.0, std::ceil(std::abs(phi_r - phi_l) * radius / step)));
  auto centre = [&](double phi) {
    return Centre{xk + radius * std::cos(phi), y + radius * std::sin(phi), xk, y, 0.0, 1.0};
  };
  Centre prev = centre(phi_l);
  for (std::size_t k = 1; k <= n; ++k) {
    const Centre c = centre(phi_l + (phi_r - phi_l) * static_cast<double>(k) /
                                        static_cast<double>(n));
    raster.arc(prev, c);
    prev = c;
  }
}

}  // namespace

double normal_angle_rad(double slope) { return std::atan2(1.0, -slope); }

Trajectory::Trajectory(double wheel_radius_m, double x_begin_m, double step_m,
                       std::vector<double> y_m, std::vector<double> slope)
    : wheel_radius_m_(wheel_radius_m), x_begin_m_(x_begin_m), step_m_(step_m),
      inv_step_(1.0 / step_m), last_(static_cast<double>(y_m.size()) - 1.0), y_(std::move(y_m)),
      slope_(std::move(slope)) {
  if (!(wheel_radius_m > 0.0) || !(step_m > 0.0) || y_.size() < 2 || y_.size() != slope_.size())
    throw std::invalid_argument("trajectory needs a positive radius and step and >= 2 nodes");
}

Trajectory Trajectory::build(const Road& road, double wheel_radius_m, double x_begin_m,
                             double x_end_m, double step_m) {
  if (!(wheel_radius_m > 0.0)) throw std::invalid_argument("wheel radius must be positive");
  if (!(step_m > 0.0)) throw std::invalid_argument("trajectory step must be positive");
  if (!std::isfinite(x_begin_m) || !std::isfinite(x_end_m)) throw std::invalid_argument("trajectory range is not finite");
  if (!(x_end_m > x_begin_m)) throw std::invalid_argument("trajectory range is empty");
  const double nodes = std::ceil((x_end_m - x_begin_m) / step_m) + 1.0;
  if (!(nodes <= kMaxTrajectoryNodes)) {
    char what[256];
    std::snprintf(what, sizeof what,
                  "the trajectory over [%g, %g] m at a step of %g m would need %.3g nodes, more than the "
                  "limit of %.3g: give a coarser step or a shorter range", x_begin_m, x_end_m, step_m, nodes,
                  kMaxTrajectoryNodes);
    throw std::invalid_argument(what);
  }
  const auto n = static_cast<std::size_t>(nodes);
  Rasteriser raster(wheel_radius_m, x_begin_m, step_m, n);
  // Road points up to 2R beyond the grid can carry a grid node's highest centre.
  const double a = x_begin_m - 2.0 * wheel_radius_m;
  const double b = x_begin_m + static_cast<double>(n - 1) * step_m + 2.0 * wheel_radius_m;
  std::vector<double> cuts{a};
  for (double k : road.kinks_m())
    if (k > a && k < b) cuts.push_back(k);
  cuts.push_back(b);
  for (std::size_t p = 0; p + 1 < cuts.size(); ++p)
    rasterise_piece(road, cuts[p], cuts[p + 1], wheel_radius_m, step_m, raster);
  for (std::size_t p = 1; p + 1 < cuts.size(); ++p)
    rasterise_kink(road, cuts[p], wheel_radius_m, step_m, raster);
  for (std::size_t k = 0; k < raster.y().size(); ++k)
    if (!std::isfinite(raster.y()[k]))
      throw std::domain_error("no wheel-centre height found at x = " +
                              std::to_string(x_begin_m + static_cast<double>(k) * step_m) +
                              " m: the road rises or turns there too sharply for a grid step of " +
                              std::to_string(step_m) + " m");
  return Trajectory(wheel_radius_m, x_begin_m, step_m, std::move(raster.y()),
                    std::move(raster.slope()));
}

void write_trajectory_csv(const Trajectory& trajectory, const std::string& path) {
  AtomicFile file(path);
  std::FILE* f = file.handle();
  std::fprintf(f, "# trackride nominal wheel-centre trajectory\n# wheel_radius_m=%.17g\n",
               trajectory.wheel_radius_m());
  std::fputs("x_m,y_m,normal_angle_rad\n", f);
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    const double x = trajectory.x_begin_m() + static_cast<double>(k) * trajectory.step_m();
    std::fprintf(f, "%.17g,%.12g,%.12g\n", x, trajectory.node_y_m(k),
                 normal_angle_rad(trajectory.node_slope(k)));
  }
  file.commit();
}

Trajectory read_trajectory_csv(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path + ": not a regular file");
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open trajectory file");
  std::string line;
  double radius = 0.0;
  std::vector<double> x, y, slope;
  std::size_t line_no = 0;
  bool header = false;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ": line " + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    if (line[0] == '#') {
      const auto pos = line.find("wheel_radius_m=");
      if (pos != std::string::npos) {
        char* end = nullptr;
        const std::string value = line.substr(pos + 15);
        radius = std::strtod(value.c_str(), &end);
        if (end == value.c_str() || !std::isfinite(radius)) fail("wheel_radius_m= is not a number");
      }
      continue;
    }
    if (!header) {
      if (line != "x_m,y_m,normal_angle_rad") fail("expected header x_m,y_m,normal_angle_rad");
      header = true;
      continue;
    }
    double xv, yv, av;
    char c1, c2;
    std::istringstream row(line);
    if (!(row >> xv >> c1 >> yv >> c2 >> av) || c1 != ',' || c2 != ',' || !std::isfinite(xv) ||
        !std::isfinite(yv) || !(av > 0.0 && av < 3.14159265358979))
      fail("expected three finite numbers x_m,y_m,normal_angle_rad in (0, pi)");
    x.push_back(xv);
    y.push_back(yv);
    slope.push_back(-std::cos(av) / std::sin(av));
  }
  if (!(radius > 0.0)) throw std::runtime_error(path + ": missing '# wheel_radius_m=' line");
  if (x.size() < 2) throw std::runtime_error(path + ": fewer than 2 trajectory rows");
  const double step = (x.back() - x.front()) / static_cast<double>(x.size() - 1);
  for (std::size_t k = 1; k < x.size(); ++k)
    if (std::abs(x[k] - x[k - 1] - step) > 1e-6 * step)
      throw std::runtime_error(path + ": x_m is not uniformly spaced at row " +
                               std::to_string(k + 1));
  return Trajectory(radius, x.front(), step, std::move(y), std::move(slope));
}

}  // namespace trackride

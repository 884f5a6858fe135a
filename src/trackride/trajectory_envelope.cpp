// Envelope stage of the trajectory: the road's offset curve (eq 15),
// max-rasterised onto the grid (eq 16's highest branch), each node keeping the
// candidate that won it (docs/MODEL.md s4, steps 1-5).
#include "trackride/trajectory_envelope.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace trackride::envelope {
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
  // Nodes k0 .. k0 + n - 1 of the grid x_begin + k step of `total` nodes,
  // written into y[0, n) and slope[0, n) (the caller's storage, so that no
  // part needs a buffer of its own).
  // With `contact` (n entries, or null), each node also keeps where its
  // winning candidate touches the road and whether on a kink's arc, for the
  // exact envelope of the quintic fit (polish_node).
  Rasteriser(double radius, double x_begin, double step, std::size_t total, std::size_t k0,
             std::size_t n, double* y, double* slope, NodeContact* contact = nullptr)
      : radius_(radius), x_begin_(x_begin), step_(step), inv_step_(1.0 / step), total_(total),
        k0_(k0), n_(n), y_(y), slope_(slope), contact_(contact) {
    std::fill(y_, y_ + n_, -std::numeric_limits<double>::infinity());
    std::fill(slope_, slope_ + n_, 0.0);
  }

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
      offer(j, x, a.s + t * h, f, fp, false);
    }
  }

  // Arc of the circle about a kink at (s, road_y), between centres a and b.
  void arc(const Centre& a, const Centre& b) {
    std::size_t j0, j1;
    if (!cover(a.x, b.x, j0, j1)) return;
    for (std::size_t j = j0; j <= j1; ++j) {
      const double x = node_x(j);
      const double h = std::sqrt(std::max(radius_ * radius_ - (x - a.s) * (x - a.s), 0.0));
      offer(j, x, a.s, a.road_y, h > 0.0 ? (a.s - x) / h : 0.0, true);
    }
  }

  const double* y() const { return y_; }
  std::size_t size() const { return n_; }
  // The smooth piece of road the chords offered next lie on.
  void set_piece(double lo, double hi) {
    piece_lo_ = lo;
    piece_hi_ = hi;
  }

 private:
  // j is a global node index.
  double node_x(std::size_t j) const { return x_begin_ + static_cast<double>(j) * step_; }

  // Grid nodes j0..j1 (global) with x in [min(xa, xb), max(xa, xb)], among
  // those held; false if none. The same nodes whatever part of the grid is
  // held. Integer rounding instead of ceil/floor (library calls on baseline
  // x86-64).
  bool cover(double xa, double xb, std::size_t& j0, std::size_t& j1) const {
    const double u_lo = (std::min(xa, xb) - x_begin_) * inv_step_;
    const double u_hi = (std::max(xa, xb) - x_begin_) * inv_step_;
    const double last = static_cast<double>(total_ - 1);
    if (u_hi < 0.0 || u_lo > last) return false;
    std::size_t lo = 0;
    if (u_lo > 0.0) {
      lo = static_cast<std::size_t>(u_lo);
      if (static_cast<double>(lo) < u_lo) ++lo;  // ceil
    }
    const std::size_t hi = u_hi >= last ? total_ - 1 : static_cast<std::size_t>(u_hi);  // floor
    j0 = std::max(lo, k0_);
    j1 = std::min(hi, k0_ + n_ - 1);
    return j0 <= j1;
  }

  // Candidate: circle about road point (s, road_y) at node x, with the
  // envelope slope there (the road slope at the contact point).
  void offer(std::size_t j, double x, double s, double road_y, double slope, bool arc) {
    const double d = x - s;
    const double y = road_y + std::sqrt(std::max(radius_ * radius_ - d * d, 0.0));
    if (y > y_[j - k0_]) {
      y_[j - k0_] = y;
      slope_[j - k0_] = slope;
      if (contact_) contact_[j - k0_] = {s, piece_lo_, piece_hi_, arc, arc ? 1.0 : 0.0};
    }
  }

  double radius_, x_begin_, step_, inv_step_;
  std::size_t total_, k0_;
  std::size_t n_;
  double *y_, *slope_;
  NodeContact* contact_;
  double piece_lo_ = 0.0, piece_hi_ = 0.0;
};

// The road is sampled every two grid steps; a chord longer than four grid
// steps is bisected (where the road bends sharply, e.g. a fitted step, the
// offset point sweeps an arc of radius R between samples). Both factors are
// the largest for which the brute-force tests still hold to 1e-9 m.
// Bisection is bounded twice: in depth (48, where a chord stays long however
// short in s, across a jump of the offset curve) and in the chords one sample
// interval may split into (2^14: a fitted step of some 60 m within one
// sample). A road that needs more rises too steeply for the grid, and is
// refused naming x (found by a hostile user: 1e8 m of rise within 5 m used
// to be bisected without end).
constexpr double kSampleSteps = 2.0;
constexpr double kLongChord = 4.0;
constexpr int kDeepestBisection = 48;
constexpr long kChordsPerSample = 1 << 14;

// The chord from `from` to `to`, bisected in s until consecutive centres are
// at most kLongChord grid steps apart; chords on a dominated fold (both ends,
// and the midpoint of a long one, moving backwards) are skipped. `budget`
// counts down the chords this sample interval may still split into.
void refine_chord(const Road& road, const Centre& from, const Centre& to, double radius,
                  double step, int depth, long& budget, std::size_t& hint, Rasteriser& raster) {
  const bool long_chord = distance2(from, to) > kLongChord * kLongChord * step * step;
  if (!long_chord && from.backward() && to.backward()) return;
  if (depth < kDeepestBisection && long_chord) {
    if (--budget < 0) {
      char what[256];
      std::snprintf(what, sizeof what,
                    "the road rises or turns too sharply at x = %.9g m for a trajectory grid step of %g m "
                    "(its wheel-centre curve moves %.3g m within %.3g m of road)",
                    from.s, step, std::sqrt(distance2(from, to)), to.s - from.s);
      throw std::domain_error(what);
    }
    const double mid = 0.5 * (from.s + to.s);
    const Centre cm = offset_centre(mid, road.at(mid, hint), radius);
    if (from.backward() && cm.backward() && to.backward()) return;
    refine_chord(road, from, cm, radius, step, depth + 1, budget, hint, raster);
    refine_chord(road, cm, to, radius, step, depth + 1, budget, hint, raster);
    return;
  }
  raster.chord(from, to);
}

// Offset curve of one smooth piece [a, b] of the road, sampled at a + k ds,
// k = 0..pieces; only the samples with abscissa in [s_lo, s_hi] (and their
// neighbours), so that a window's nodes see the same chords as the whole grid's.
void rasterise_piece(const Road& road, double a, double b, double s_lo, double s_hi,
                     double radius, double step, Rasteriser& raster) {
  raster.set_piece(a, b);
  const auto pieces =
      static_cast<std::size_t>(std::max(1.0, std::ceil((b - a) / (kSampleSteps * step))));
  const double ds = (b - a) / static_cast<double>(pieces);
  const std::size_t k_first =
      s_lo <= a ? 1 : std::min(pieces, static_cast<std::size_t>(std::max(1.0, std::floor((s_lo - a) / ds))));
  const std::size_t k_last =
      s_hi >= b ? pieces : std::min(pieces, static_cast<std::size_t>(std::ceil((s_hi - a) / ds)) + 1);
  std::size_t hint = 0;
  auto sample_s = [&](std::size_t k) { return k == pieces ? b : a + static_cast<double>(k) * ds; };
  // The samples a batch at a time, then their chords: the samples do not
  // depend on each other, so their road evaluations (a sin and a cos on a
  // sine road) overlap in the processor; one at a time they ran in series.
  constexpr std::size_t kBatch = 32;
  std::array<Centre, kBatch + 1> centres;  // [0]: the last batch's last sample
  centres[0] = offset_centre(sample_s(k_first - 1), road.at(sample_s(k_first - 1), hint), radius);
  for (std::size_t k0 = k_first; k0 <= k_last; k0 += kBatch) {
    const std::size_t n = std::min(kBatch, k_last + 1 - k0);
    for (std::size_t i = 0; i < n; ++i) {
      const double s1 = sample_s(k0 + i);
      RoadSample r1 = road.at(s1, hint);
      if (k0 + i == pieces) r1.slope = road.slope_left(b);
      centres[i + 1] = offset_centre(s1, r1, radius);
    }
    for (std::size_t i = 0; i < n; ++i) {
      long budget = kChordsPerSample;
      refine_chord(road, centres[i], centres[i + 1], radius, step, 0, budget, hint, raster);
    }
    centres[0] = centres[n];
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
  // The arc's contacts record the range of its centres' abscissae.
  const double x_l = prev.x, x_r = centre(phi_r).x;
  raster.set_piece(std::min(x_l, x_r), std::max(x_l, x_r));
  for (std::size_t k = 1; k <= n; ++k) {
    const Centre c = centre(phi_l + (phi_r - phi_l) * static_cast<double>(k) /
                                        static_cast<double>(n));
    raster.arc(prev, c);
    prev = c;
  }
}

}  // namespace

void rasterise(const Road& road, const std::vector<double>& cuts, double radius, double x_begin, double step,
               std::size_t total, std::size_t k0, std::size_t n, double* y, double* slope, NodeContact* contact) {
  Rasteriser raster(radius, x_begin, step, total, k0, n, y, slope, contact);
  const double s_lo = x_begin + static_cast<double>(k0) * step - 2.0 * radius;
  const double s_hi = x_begin + static_cast<double>(k0 + n - 1) * step + 2.0 * radius;
  // The pieces [cuts[p], cuts[p + 1]] that reach [s_lo, s_hi], in the whole
  // build's order, so that every part's nodes are the whole build's.
  const std::size_t p0 = static_cast<std::size_t>(
      std::max<std::ptrdiff_t>(0, std::upper_bound(cuts.begin(), cuts.end(), s_lo) - cuts.begin() - 1));
  const std::size_t p1 = static_cast<std::size_t>(
      std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(cuts.size()) - 1,
                               std::lower_bound(cuts.begin(), cuts.end(), s_hi) - cuts.begin()));
  for (std::size_t p = p0; p < p1; ++p) rasterise_piece(road, cuts[p], cuts[p + 1], s_lo, s_hi, radius, step, raster);
  for (std::size_t p = std::max<std::size_t>(p0, 1); p <= p1 && p + 1 < cuts.size(); ++p)
    rasterise_kink(road, cuts[p], radius, step, raster);
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isfinite(y[k]))
      throw std::domain_error("no wheel-centre height found at x = " +
                              std::to_string(x_begin + static_cast<double>(k0 + k) * step) +
                              " m: the road rises or turns there too sharply for a grid step of " +
                              std::to_string(step) + " m");
}

}  // namespace trackride::envelope

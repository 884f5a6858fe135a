#include "trackride/trajectory.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "trackride/output.hpp"

namespace trackride {
namespace {

// Where a node's highest candidate touches the road: the abscissa, whether
// on a kink's arc (the road point is then the corner), and the smooth piece
// of road [lo, hi] it lies on.
// (Trivially constructible: a part's array of them is written by the
// rasteriser, node by node, never cleared.)
struct NodeContact {
  double s;
  double lo, hi;
  bool arc;
};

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
      if (contact_) contact_[j - k0_] = {s, piece_lo_, piece_hi_, arc};
    }
  }

  double radius_, x_begin_, step_, inv_step_;
  std::size_t total_, k0_;
  std::size_t n_;
  double *y_, *slope_;
  NodeContact* contact_;
  double piece_lo_ = 0.0, piece_hi_ = 0.0;
};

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
void polish_node(const Road& road, double radius, double x, const NodeContact& c, std::size_t& hint, double& y,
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
  constexpr double kCusp = 1e-6, kNear_m = 1e-9;
  // The road as the piece has it: its ends are kinks, where at() gives the
  // next piece's slope, so it is looked at just inside them.
  const double inside = 1e-12 * std::max(1.0, std::abs(c.s));
  double s = c.s;
  for (int iteration = 0;; ++iteration) {
    const RoadSample r = road.at(std::clamp(s, c.lo + inside, c.hi - inside), hint);
    const double iq = 1.0 / std::sqrt(1.0 + r.slope * r.slope);
    const double dx_ds = 1.0 - radius * r.curvature_per_m * iq * iq * iq;
    if (!(dx_ds > kCusp)) {
      curvature = r.curvature_per_m / kCusp;
      return;
    }
    const double ds = (s - radius * r.slope * iq - x) / dx_ds;
    if (!(s - ds >= c.lo && s - ds <= c.hi)) {
      curvature = r.curvature_per_m / dx_ds;
      return;
    }
    if (std::abs(ds) > kNear_m) {
      if (iteration < 4) {
        s -= ds;
        continue;
      }
      // Not converged (Newton hopping over a point where the road's
      // curvature jumps, at a C1 profile's knot): the candidate's height and
      // slope stay, with this evaluation's curvature.
      curvature = r.curvature_per_m / dx_ds;
      return;
    }
    // The road at s - ds by Taylor's series to its third derivative (the
    // remainders f(4) ds^4/24, ds^3/6, ds^2/2: below rounding).
    const double f2 = r.curvature_per_m - ds * r.third_per_m2;
    const double f1 = r.slope - ds * (r.curvature_per_m - 0.5 * ds * r.third_per_m2);
    const double q1 = std::sqrt(1.0 + f1 * f1);
    y = r.y_m - ds * (r.slope - ds * (0.5 * r.curvature_per_m - ds * r.third_per_m2 / 6.0)) + radius / q1;
    slope = f1;
    curvature = f2 / (1.0 - radius * f2 / (q1 * q1 * q1));
    return;
  }
}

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
  for (std::size_t k = 1; k <= n; ++k) {
    const Centre c = centre(phi_l + (phi_r - phi_l) * static_cast<double>(k) /
                                        static_cast<double>(n));
    raster.arc(prev, c);
    prev = c;
  }
}

}  // namespace

double normal_angle_rad(double slope) { return std::atan2(1.0, -slope); }

const char* trajectory_fit_name(TrajectoryFit fit) { return fit == TrajectoryFit::kQuintic ? "quintic" : "cubic"; }

Trajectory::Trajectory(double wheel_radius_m, double x_begin_m, double step_m, std::vector<double> y_m,
                       std::vector<double> slope, std::vector<double> curvature)
    : Trajectory(wheel_radius_m, x_begin_m, step_m, NodeVector(y_m.begin(), y_m.end()),
                 NodeVector(slope.begin(), slope.end()), NodeVector(curvature.begin(), curvature.end())) {}

Trajectory::Trajectory(double wheel_radius_m, double x_begin_m, double step_m, NodeVector y_m, NodeVector slope,
                       NodeVector curvature)
    : wheel_radius_m_(wheel_radius_m), x_begin_m_(x_begin_m), step_m_(step_m),
      inv_step_(1.0 / step_m), last_(static_cast<double>(y_m.size()) - 1.0), nodes_(y_m.size()),
      fit_(curvature.empty() ? TrajectoryFit::kCubic : TrajectoryFit::kQuintic), y_(std::move(y_m)),
      slope_(std::move(slope)), curvature_(std::move(curvature)) {
  if (!(wheel_radius_m > 0.0) || !(step_m > 0.0) || y_.size() < 2 || y_.size() != slope_.size() ||
      (!curvature_.empty() && curvature_.size() != y_.size()))
    throw std::invalid_argument("trajectory needs a positive radius and step and >= 2 nodes");
}

namespace {
thread_local bool t_serial_builds = false;
constexpr std::size_t kHugePage = std::size_t{2} << 20;
constexpr std::size_t kSmallestKept = std::size_t{256} << 10, kLargestKept = std::size_t{16} << 20;
constexpr std::size_t kKeptBlocks = 8;

// The size an array of `bytes` is given: whole huge pages from 2 MB, whole
// 64 KB from kSmallestKept (so that arrays of nearly the same size share a
// class), else `bytes`.
std::size_t block_bytes(std::size_t bytes) {
  const std::size_t unit = bytes >= kHugePage ? kHugePage : bytes >= kSmallestKept ? std::size_t{64} << 10 : 1;
  return (bytes + unit - 1) / unit * unit;
}

void* fresh_block(std::size_t bytes) {
  if (bytes < kHugePage) return ::operator new(bytes);
  void* p = std::aligned_alloc(kHugePage, bytes);
  if (!p) throw std::bad_alloc();
  ::madvise(p, bytes, MADV_HUGEPAGE);  // a hint: refused, the pages are 4 KB
  return p;
}

void release_block(void* p, std::size_t bytes) noexcept {
  if (bytes < kHugePage)
    ::operator delete(p);
  else
    std::free(p);
}

// Freed blocks of kSmallestKept..kLargestKept, newest last. Never destroyed,
// so that a trajectory freed during exit still finds it.
struct KeptBlocks {
  std::mutex mutex;
  std::vector<std::pair<void*, std::size_t>> blocks;
  KeptBlocks() { blocks.reserve(kKeptBlocks); }  // so that keeping one never allocates
};
KeptBlocks& kept_blocks() {
  static KeptBlocks* const kept = new KeptBlocks;
  return *kept;
}
}  // namespace

void* allocate_nodes(std::size_t bytes) {
  const std::size_t size = block_bytes(bytes);
  if (size >= kSmallestKept && size <= kLargestKept) {
    KeptBlocks& kept = kept_blocks();
    const std::lock_guard<std::mutex> lock(kept.mutex);
    for (auto b = kept.blocks.rbegin(); b != kept.blocks.rend(); ++b)
      if (b->second == size) {
        void* p = b->first;
        kept.blocks.erase(std::next(b).base());
        return p;
      }
  }
  return fresh_block(size);
}

void free_nodes(void* p, std::size_t bytes) noexcept {
  const std::size_t size = block_bytes(bytes);
  if (p && size >= kSmallestKept && size <= kLargestKept) {
    KeptBlocks& kept = kept_blocks();
    std::pair<void*, std::size_t> evicted{nullptr, 0};
    {
      const std::lock_guard<std::mutex> lock(kept.mutex);
      if (kept.blocks.size() == kKeptBlocks) {
        evicted = kept.blocks.front();
        kept.blocks.erase(kept.blocks.begin());
      }
      kept.blocks.emplace_back(p, size);
    }
    if (evicted.first) release_block(evicted.first, evicted.second);
    return;
  }
  release_block(p, size);
}

SerialTrajectoryBuilds::SerialTrajectoryBuilds() : previous_(t_serial_builds) { t_serial_builds = true; }
SerialTrajectoryBuilds::~SerialTrajectoryBuilds() { t_serial_builds = previous_; }

unsigned trajectory_build_threads() {
  return t_serial_builds ? 1u : std::max(1u, std::thread::hardware_concurrency());
}

// The grid, the road and its smooth pieces: what every chunk is built from.
struct Trajectory::Source {
  const Road* road = nullptr;
  std::shared_ptr<const Road> owned;  // a windowed trajectory keeps its road
  double radius = 0, x_begin = 0, step = 0;
  std::size_t nodes = 0, chunk = 0;
  TrajectoryFit fit = TrajectoryFit::kCubic;
  std::vector<double> cuts;  // the pieces' ends: the range's ends and the kinks between
  TrajectoryCheck check;
  const std::atomic<int>* stop = nullptr;

  // `max_nodes`: kMaxTrajectoryNodes for a whole build; a windowed one holds
  // a few chunks, and its limit only keeps node indices exact in a double.
  Source(const Road& r, double radius_m, double x_begin_m, double x_end_m, double step_m, double max_nodes)
      : road(&r), radius(radius_m), x_begin(x_begin_m), step(step_m) {
    if (!(radius_m > 0.0)) throw std::invalid_argument("wheel radius must be positive");
    if (!(step_m > 0.0)) throw std::invalid_argument("trajectory step must be positive");
    if (!std::isfinite(x_begin_m) || !std::isfinite(x_end_m)) throw std::invalid_argument("trajectory range is not finite");
    if (!(x_end_m > x_begin_m)) throw std::invalid_argument("trajectory range is empty");
    const double n = std::ceil((x_end_m - x_begin_m) / step_m) + 1.0;
    if (!(n <= max_nodes)) {
      char what[256];
      std::snprintf(what, sizeof what,
                    "the trajectory over [%g, %g] m at a step of %g m would need %.3g nodes, more than the "
                    "limit of %.3g: give a coarser step or a shorter range", x_begin_m, x_end_m, step_m, n,
                    max_nodes);
      throw std::invalid_argument(what);
    }
    nodes = static_cast<std::size_t>(n);
    // Road points up to 2R beyond the grid can carry a grid node's highest centre.
    const double a = x_begin - 2.0 * radius;
    const double b = x_begin + static_cast<double>(nodes - 1) * step + 2.0 * radius;
    cuts.push_back(a);
    for (double k : road->kinks_m())
      if (k > a && k < b) cuts.push_back(k);
    cuts.push_back(b);
  }

  // Nodes [k0, k1) into y[0, k1 - k0), slope[...] and (quintic) curvature[...], in parts of a few ms
  // of work with a look at the stop flag before each. The parts are
  // independent, so they are built on up to trajectory_build_threads()
  // threads, each writing its own slice: the same nodes as one thread's, bit
  // for bit; of several failures the first part's is thrown, as one thread
  // would throw it.
  void build(std::size_t k0, std::size_t k1, double* y, double* slope, double* curvature) const {
    constexpr std::size_t kPart = 1 << 16;
    const std::size_t parts = (k1 - k0 + kPart - 1) / kPart;
    const unsigned threads = static_cast<unsigned>(std::min<std::size_t>(trajectory_build_threads(), parts));
    auto part = [&](std::size_t k) {
      build_part(k, std::min(k1, k + kPart), y + (k - k0), slope + (k - k0),
                 curvature ? curvature + (k - k0) : nullptr);
    };
    if (threads <= 1) {
      for (std::size_t k = k0; k < k1; k += kPart) {
        if (stop && stop->load() != 0) throw Interrupted(stop->load());
        part(k);
      }
      return;
    }
    std::vector<std::exception_ptr> errors(parts);
    std::vector<char> built(parts, 0);
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
      const SerialTrajectoryBuilds serial;  // a part is one thread's work
      for (std::size_t p = next++; p < parts; p = next++) {
        if (stop && stop->load() != 0) return;
        const std::size_t k = k0 + p * kPart;
        try {
          part(k);
          built[p] = 1;
        } catch (...) {
          errors[p] = std::current_exception();
        }
      }
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
    for (std::size_t p = 0; p < parts; ++p) {
      if (errors[p]) std::rethrow_exception(errors[p]);
      if (!built[p]) throw Interrupted(stop->load());
    }
  }

  // The pieces and kinks within 2R of nodes [k0, k1), in the whole build's
  // order, so that the values are the whole build's; with `curvature` (the
  // quintic fit) every node then polished to the exact envelope.
  void build_part(std::size_t k0, std::size_t k1, double* y, double* slope, double* curvature) const {
    const std::unique_ptr<NodeContact[]> contact(curvature ? new NodeContact[k1 - k0] : nullptr);
    Rasteriser raster(radius, x_begin, step, nodes, k0, k1 - k0, y, slope, contact.get());
    const double s_lo = x_begin + static_cast<double>(k0) * step - 2.0 * radius;
    const double s_hi = x_begin + static_cast<double>(k1 - 1) * step + 2.0 * radius;
    // The pieces [cuts[p], cuts[p + 1]] that reach [s_lo, s_hi].
    const std::size_t p0 = static_cast<std::size_t>(
        std::max<std::ptrdiff_t>(0, std::upper_bound(cuts.begin(), cuts.end(), s_lo) - cuts.begin() - 1));
    const std::size_t p1 = static_cast<std::size_t>(
        std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(cuts.size()) - 1,
                                 std::lower_bound(cuts.begin(), cuts.end(), s_hi) - cuts.begin()));
    for (std::size_t p = p0; p < p1; ++p)
      rasterise_piece(*road, cuts[p], cuts[p + 1], s_lo, s_hi, radius, step, raster);
    for (std::size_t p = std::max<std::size_t>(p0, 1); p <= p1 && p + 1 < cuts.size(); ++p)
      rasterise_kink(*road, cuts[p], radius, step, raster);
    for (std::size_t k = 0; k < raster.size(); ++k)
      if (!std::isfinite(raster.y()[k]))
        throw std::domain_error("no wheel-centre height found at x = " +
                                std::to_string(x_begin + static_cast<double>(k0 + k) * step) +
                                " m: the road rises or turns there too sharply for a grid step of " +
                                std::to_string(step) + " m");
    if (!curvature) return;
    std::size_t hint = 0;
    for (std::size_t k = 0; k < k1 - k0; ++k) {
      curvature[k] = 0.0;
      polish_node(*road, radius, x_begin + static_cast<double>(k0 + k) * step, contact[k], hint, y[k], slope[k],
                  curvature[k]);
    }
  }
};

Trajectory Trajectory::build(const Road& road, double wheel_radius_m, double x_begin_m,
                             double x_end_m, double step_m, const std::atomic<int>* stop, TrajectoryFit fit) {
  Source src(road, wheel_radius_m, x_begin_m, x_end_m, step_m, kMaxTrajectoryNodes);
  src.stop = stop;
  const bool quintic = fit == TrajectoryFit::kQuintic;
  NodeVector y(src.nodes), slope(src.nodes), curvature(quintic ? src.nodes : 0);
  src.build(0, src.nodes, y.data(), slope.data(), quintic ? curvature.data() : nullptr);
  return Trajectory(wheel_radius_m, x_begin_m, step_m, std::move(y), std::move(slope), std::move(curvature));
}

Trajectory Trajectory::windowed(std::shared_ptr<const Road> road, double wheel_radius_m,
                                double x_begin_m, double x_end_m, double step_m,
                                std::size_t chunk_nodes, double x_from_m, double x_to_m, TrajectoryCheck check,
                                const std::atomic<int>* stop, TrajectoryFit fit) {
  if (!road) throw std::invalid_argument("windowed trajectory needs a road");
  if (chunk_nodes < 2) throw std::invalid_argument("trajectory chunks need at least 2 nodes");
  auto src = std::make_shared<Source>(*road, wheel_radius_m, x_begin_m, x_end_m, step_m, kMaxWindowedTrajectoryNodes);
  src->owned = std::move(road);
  src->chunk = chunk_nodes;
  src->check = std::move(check);
  src->stop = stop;
  src->fit = fit;
  Trajectory t;
  t.fit_ = fit;
  t.wheel_radius_m_ = wheel_radius_m;
  t.x_begin_m_ = x_begin_m;
  t.step_m_ = step_m;
  t.inv_step_ = 1.0 / step_m;
  t.nodes_ = src->nodes;
  t.last_ = static_cast<double>(src->nodes) - 1.0;
  t.source_ = std::move(src);
  t.cover(x_from_m, x_to_m);
  return t;
}

void Trajectory::cover(double x_lo_m, double x_hi_m) {
  if (!source_) return;
  const Source& src = *source_;
  auto index = [&](double x) {
    const double u = (x - x_begin_m_) * inv_step_;
    return u <= 0.0 ? std::size_t{0} : u >= last_ ? nodes_ - 1 : static_cast<std::size_t>(u);
  };
  const std::size_t k_lo = index(x_lo_m), k_hi = std::min(nodes_ - 1, index(x_hi_m) + 1);
  if (!y_.empty() && k_lo >= first_ && k_hi < first_ + y_.size()) return;
  constexpr std::size_t kChunksHeld = 3;
  const std::size_t c = src.chunk;
  const std::size_t begin = k_lo / c * c;
  const std::size_t end = std::min(nodes_, begin + kChunksHeld * c);
  if (k_hi >= end)
    throw std::logic_error("trajectory window of " + std::to_string(kChunksHeld * c) +
                           " nodes is shorter than the span asked for");
  const bool quintic = fit_ == TrajectoryFit::kQuintic;
  NodeVector y(end - begin), slope(end - begin), curvature(quintic ? end - begin : 0);
  std::vector<std::size_t> built;
  for (std::size_t k0 = begin; k0 < end; k0 += c) {
    const std::size_t k1 = std::min(end, k0 + c);
    if (!y_.empty() && k0 >= first_ && k1 <= first_ + y_.size()) {  // held already
      auto keep = [&](const NodeVector& from, NodeVector& to) {
        std::copy(from.begin() + static_cast<std::ptrdiff_t>(k0 - first_),
                  from.begin() + static_cast<std::ptrdiff_t>(k1 - first_), to.begin() + static_cast<std::ptrdiff_t>(k0 - begin));
      };
      keep(y_, y);
      keep(slope_, slope);
      if (quintic) keep(curvature_, curvature);
      continue;
    }
    src.build(k0, k1, y.data() + (k0 - begin), slope.data() + (k0 - begin),
              quintic ? curvature.data() + (k0 - begin) : nullptr);
    built.push_back(k0);
  }
  // Each new chunk is checked with its neighbours' nodes, where held, so that
  // no pair of consecutive nodes escapes the check.
  if (src.check)
    for (std::size_t k0 : built) {
      const std::size_t from = k0 > begin ? k0 - 1 : k0, to = std::min(end, k0 + c + 1);
      src.check(from, y.data() + (from - begin), to - from);
    }
  y_ = std::move(y);
  slope_ = std::move(slope);
  curvature_ = std::move(curvature);
  first_ = begin;
}

void write_trajectory_csv(Trajectory& trajectory, const std::string& path, const std::atomic<int>* stop) {
  AtomicFile file(path);
  std::FILE* f = file.handle();
  const bool quintic = trajectory.fit() == TrajectoryFit::kQuintic;
  std::fprintf(f, "# trackride nominal wheel-centre trajectory\n# wheel_radius_m=%.17g\n# x_begin_m=%.17g\n"
               "# step_m=%.17g\n# fit=%s\n",
               trajectory.wheel_radius_m(), trajectory.x_begin_m(), trajectory.step_m(),
               trajectory_fit_name(trajectory.fit()));
  std::fputs(quintic ? "x_m,y_m,normal_angle_rad,slope,curvature_per_m\n" : "x_m,y_m,normal_angle_rad,slope\n", f);
  for_each_trajectory_node(
      trajectory,
      [f, quintic](const TrajectoryNode& n) {
        std::fprintf(f, "%.17g,%.17g,%.17g,%.17g", n.x_m, n.y_m, normal_angle_rad(n.slope), n.slope);
        if (quintic) std::fprintf(f, ",%.17g", n.curvature_per_m);
        std::fputc('\n', f);
      },
      stop);
  file.commit();
}

void for_each_trajectory_node(Trajectory& trajectory, const std::function<void(const TrajectoryNode&)>& fn,
                              const std::atomic<int>* stop) {
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    const double x = trajectory.x_begin_m() + static_cast<double>(k) * trajectory.step_m();
    if (k >= trajectory.window_end()) trajectory.cover(x, x);
    if (stop && k % 65536 == 0 && stop->load() != 0) throw Interrupted(stop->load());
    fn({x, trajectory.node_y_m(k), trajectory.node_slope(k), trajectory.node_curvature_per_m(k)});
  }
}

Trajectory read_trajectory_csv(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path + ": not a regular file");
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open trajectory file");
  std::string line;
  std::optional<double> radius, x_begin, step;
  std::vector<double> x, y, slope, curvature;
  std::size_t line_no = 0, columns = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ": line " + std::to_string(line_no) + ": " + what);
  };
  // "# key=number" lines: the radius, and the grid written exactly.
  auto comment_number = [&](const std::string& key, std::optional<double>& value) {
    const auto pos = line.find(key + "=");
    if (pos == std::string::npos) return;
    char* end = nullptr;
    const std::string text = line.substr(pos + key.size() + 1);
    value = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || !std::isfinite(*value)) fail(key + "= is not a number");
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      comment_number("wheel_radius_m", radius);
      comment_number("x_begin_m", x_begin);
      comment_number("step_m", step);
      continue;
    }
    if (columns == 0) {
      if (line == "x_m,y_m,normal_angle_rad") columns = 3;  // earlier versions', 12 digits
      else if (line == "x_m,y_m,normal_angle_rad,slope") columns = 4;
      else if (line == "x_m,y_m,normal_angle_rad,slope,curvature_per_m") columns = 5;
      else fail("expected header x_m,y_m,normal_angle_rad[,slope[,curvature_per_m]]");
      continue;
    }
    std::istringstream row(line);
    double v[5];
    char comma = ',';
    bool ok = static_cast<bool>(row >> v[0]);
    for (std::size_t c = 1; ok && c < columns; ++c) ok = (row >> comma >> v[c]) && comma == ',';
    std::string rest;
    if (!ok || (row >> rest) || !std::all_of(v, v + columns, [](double d) { return std::isfinite(d); }) ||
        !(v[2] > 0.0 && v[2] < 3.14159265358979))
      fail("expected " + std::to_string(columns) + " finite numbers, normal_angle_rad in (0, pi)");
    x.push_back(v[0]);
    y.push_back(v[1]);
    slope.push_back(columns >= 4 ? v[3] : -std::cos(v[2]) / std::sin(v[2]));
    if (columns == 5) curvature.push_back(v[4]);
  }
  if (!radius || !(*radius > 0.0)) throw std::runtime_error(path + ": missing '# wheel_radius_m=' line");
  if (x.size() < 2) throw std::runtime_error(path + ": fewer than 2 trajectory rows");
  // The grid: as written (exactly), or from the first and last x of an earlier version's file.
  const double x0 = x_begin.value_or(x.front());
  const double h = step.value_or((x.back() - x.front()) / static_cast<double>(x.size() - 1));
  if (!(h > 0.0)) throw std::runtime_error(path + ": step_m= must be positive");
  for (std::size_t k = 0; k < x.size(); ++k)
    if (std::abs(x[k] - (x0 + static_cast<double>(k) * h)) > 1e-6 * h)
      throw std::runtime_error(path + ": x_m is not uniformly spaced at row " + std::to_string(k + 1));
  return Trajectory(*radius, x0, h, std::move(y), std::move(slope), std::move(curvature));
}

}  // namespace trackride

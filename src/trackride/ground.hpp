// Track-on-ground stage: where the band's lower run rests on the terrain
// between and beyond the road wheels (docs/MODEL.md s8b).
//
// The paper's band runs straight from one circle to the next. On the ground
// it is a taut string: it rests on the crests that rise above that straight
// line and bridges the dips, so that a crest between two wheels carries part
// of their load through the band's tension, and the runs to the sprocket and
// the idler meet an obstacle before the end wheels do. This stage finds that
// string for one lower span; dynamics.cpp folds its forces into eqs 1-3, 13
// and 19.
#pragma once

#include <array>

#include "trackride/road.hpp"
#include "trackride/vehicle.hpp"

namespace trackride {

/// Nodes the band may bend over: fixed to the road, at x = k kGroundNodeSpacing_m
/// (so that the band's string changes continuously as the vehicle moves: a
/// node joins or leaves it where it is in line with its neighbours), at most
/// kMaxGroundNodes - 2 per span (a longer span takes every second, third ..
/// node of the grid).
constexpr int kMaxGroundNodes = 64;
constexpr double kGroundNodeSpacing_m = 0.025;
/// A node touches the band only if the road under it rises above the
/// straight band by more than this (round-off of a span lying on flat ground
/// must not count as a contact).
constexpr double kGroundTolerance_m = 1e-9;

/// One end of a lower span: the circle the band leaves (the rear one) or
/// meets (the front one), ground frame.
struct SpanEnd {
  Vec2 centre_m{0, 0};
  double radius_m = 0;
  /// A road wheel: where the band leaves (meets) it below the road, as under
  /// a compliant wheel pressed in, the ground is pressed in to that point
  /// (not the sprocket or the idler, which never press it).
  bool presses_ground = false;
  /// A road wheel standing on the ground: where it touches it (on its
  /// circle), the first node the band may rest on, so that a band leaving
  /// the wheel onto a crest follows the road from there.
  bool touching = false;
  Vec2 contact_m{0, 0};
};

/// The band of one lower span where it rests on the ground.
struct SpanOnGround {
  int count = 0;                                ///< ground nodes the band bends over; 0: straight
  std::array<Vec2, kMaxGroundNodes> vertex_m{};  ///< those nodes (ground frame), rear to front
  Vec2 depart_m{0, 0}, arrive_m{0, 0};          ///< where the band leaves the rear circle, meets the front one
  Vec2 depart_dir{1, 0}, arrive_dir{1, 0};      ///< unit directions of the first and the last piece
  /// Piece lengths, m: depart -> vertex 0, vertex k-1 -> vertex k, last vertex -> arrive.
  std::array<double, kMaxGroundNodes + 1> piece_m{};
  double length_m() const;
};

/// Finds where the band stretched from circle `rear` to circle `front`
/// (straight from `depart_m` to `arrive_m`, their common tangent's points,
/// ground frame, m) rests on `road`. Nodes sit on the road's grid of
/// kGroundNodeSpacing_m strictly between the ends' x; the road under each
/// is lowered by the depths of the band's ends below the road where an end
/// presses the ground, interpolated linearly along the span (the ground
/// beside a penetrating wheel is pressed in with it, and a straight band
/// between pressed wheels on flat ground lies exactly on it). The band is
/// the upper hull of the rear circle, the nodes above the straight band and
/// the front circle: it leaves the rear circle on the tangent to the first
/// node it rests on and meets the front one on the tangent from the last.
/// A touching end's contact point is a node too, kept where the band turns
/// down over it (the road there is a crest the wheel stands on): the band
/// then leaves the circle at that point, along the circle, with a piece of
/// length 0 (or meets it there).
/// out.count is 0 when no node rises above the straight band, or when the
/// span does not run forward (its x does not increase).
void find_span_on_ground(const Road& road, const SpanEnd& rear, const SpanEnd& front, const Vec2& depart_m,
                         const Vec2& arrive_m, SpanOnGround& out);

/// What the ground does to the band of one span, per newton of the tension
/// with which the band leaves the span's rear circle (docs/MODEL.md s8b).
/// With friction phi (F_f = phi N along the band's direction at a node,
/// eq 9 as at the wheels) the tension passes each node by the factor
/// tau = (u_in . t - phi u_in . n) / (u_out . t - phi u_out . n), t the
/// bisector of the band's directions in and out, n = k x t.
struct SpanGroundLoad {
  double phi = 0;                ///< the friction coefficient used (held, see span_ground_load)
  double rho = 1;                ///< tension meeting the front circle per newton leaving the rear one
  double weighted_length_m = 0;  ///< sum of piece length times its tension per newton leaving the rear circle
  Vec2 force_per_N{0, 0};        ///< the ground's force on the band (ground frame)
  double moment_per_N_m = 0;     ///< its moment about the point `about`, k-component
  double normal_per_N = 0;       ///< the sum of its normal components (for the friction's power)
};

/// The ground's load on span `s` for friction coefficient `phi`, its moment
/// about `about` (ground frame). Where phi would take a node's numerator or
/// denominator of tau below `hold` times its frictionless value cos(beta)
/// (|phi| tan(beta) > 1 - hold, beta half the node's turn), phi is held at
/// that bound, as at the wheels (kFrictionHold). Writes `out`.
void span_ground_load(const SpanOnGround& s, double phi, double hold, const Vec2& about, SpanGroundLoad& out);

}  // namespace trackride

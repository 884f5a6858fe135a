// Band stage: the path of the track band around sprocket, road wheels and
// idler (chassis frame), its lower tangents, top run and wrap arcs.
#pragma once

#include <vector>

#include "trackride/vehicle.hpp"

namespace trackride {

struct Circle {
  Vec2 centre_m;
  double radius_m;
};

/// The band runs counter-clockwise round the circles in loop order
/// k = 0 (sprocket), 1..N (road wheels, rear to front), N+1 (idler), every
/// circle on its left. Span j is the free run from circle j to circle j+1
/// (mod K): span 0 is the paper's segment 1 (sprocket to wheel 1), span N+1
/// the top run (idler to sprocket).
struct BandPath {
  std::vector<Vec2> depart_m;     ///< span j leaves circle j here
  std::vector<Vec2> arrive_m;     ///< span j meets circle j+1 here
  std::vector<Vec2> direction;    ///< unit vector of span j where it leaves circle j
  std::vector<Vec2> normal;       ///< unit outward normal there (direction turned clockwise)
  /// The same where span j meets circle j+1: equal to direction and normal
  /// for a straight span, not where the band rests on the ground (ground.hpp).
  std::vector<Vec2> arrive_direction, arrive_normal;
  std::vector<double> span_m;     ///< free length of span j (over the ground nodes it rests on)
  std::vector<double> wrap_rad;   ///< signed wrap angle on circle k (negative: wheel above its
                                  ///< neighbours' line); sprocket and idler in [-pi/2, 3pi/2)
  std::vector<double> segment_m;  ///< S_j of eq 13: span j plus half the wrap arc at each end
  double total_m = 0;             ///< S of eq 13

  void resize(std::size_t circles);
};

/// Sets the loop's end circles, circles[0] (rear) and circles[N+1] (front),
/// to the sprocket and the idler of `vehicle` in its layout (chassis frame);
/// `circles` has N + 2 entries.
void set_end_circles(const VehicleParams& vehicle, std::vector<Circle>& circles);

/// Computes the path for `circles` (>= 3, in loop order), every span
/// straight. Returns false when a circle lies inside its neighbour (no
/// tangent exists); overlapping circles are fine. No allocation when `path`
/// is already sized.
bool compute_band_path(const std::vector<Circle>& circles, BandPath& path);

/// The wraps, total_m and segment_m of `path` from its spans' normals and
/// lengths as they stand (compute_band_path ends with it; call it again after
/// changing a span's ends, as the band resting on the ground does).
void finish_band_path(const std::vector<Circle>& circles, BandPath& path);

}  // namespace trackride

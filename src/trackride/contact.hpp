// Contact stage of the traditional model: the wheel circle against the road
// profile itself (paper eq 8), the 2-D closest-point search the reduced model
// replaces by its precomputed trajectory.
#pragma once

#include <array>
#include <vector>

#include "trackride/road.hpp"
#include "trackride/trajectory.hpp"
#include "trackride/vehicle.hpp"

namespace trackride {

/// One place where the wheel circle overlaps the road.
struct RoadContact {
  Vec2 road_point{0, 0};      ///< P: a local closest point of the road to the centre, ground frame, m
  Vec2 normal{0, 1};          ///< unit, from P toward the centre W (the road's outward normal at P)
  double penetration_m = 0;   ///< delta = R_w - |W - P|, > 0
};

/// At most this many separate contacts per wheel (a wheel bridging a narrow
/// gap touches both edges; more than four is not a road a wheel can ride).
constexpr int kMaxContactsPerWheel = 4;

struct WheelContacts {
  std::array<RoadContact, kMaxContactsPerWheel> contact;
  int count = 0;
  double clearance_m = 0;  ///< min over the road of |W - P| - R_w (negative while penetrating)
  std::vector<double> samples_m;  ///< scratch: the abscissae searched
};

/// Finds every local minimum of the distance from `centre_m` (ground frame,
/// m) to the road y = f(x) closer than `radius_m`. The distance is sampled on
/// a grid fixed to the road (spacing radius / 8, so the same features are
/// found wherever the wheel is) plus every knot of a measured profile (a
/// linear piece has at most one closest point), and each sign change of its derivative
/// (x - x_W) + (f - y_W) f' from - to + is refined by safeguarded Newton
/// (bisection at a kink) to 1e-13 m. Returns false when the centre is below
/// the road surface (no outward normal exists there).
bool find_road_contacts(const Road& road, const Vec2& centre_m, double radius_m,
                        WheelContacts& out);

/// The same contact read off the precomputed trajectory, the road dilated by
/// the wheel (docs/MODEL.md s8c): a centre W below the trajectory curve
/// penetrates the road by its distance delta to that curve along the
/// curve's normal n at the foot point F (Newton on (x - x_W) + (f_wc(x) -
/// y_W) f_wc'(x) = 0 from x_W; on the smooth parts of the dilation F + (-R) n
/// is the road point P closest to W and delta = R - |W - P|). At most one
/// contact, none when W is on or above the curve; clearance_m is -delta, or
/// the gap above the curve times cos of its slope. `radius_m` must be the
/// trajectory's wheel radius.
void trajectory_contact(const Trajectory& trajectory, const Vec2& centre_m, double radius_m, WheelContacts& out);

}  // namespace trackride

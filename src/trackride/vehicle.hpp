// Vehicle parameters (paper Table 1 plus the parameters the paper leaves out).
// SI units throughout. Positions are of points relative to the chassis centre
// of mass C, expressed in the chassis frame (x forward, y up): p_CB_C etc.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <optional>
#include <utility>
#include <vector>

namespace trackride {

using Vec2 = Eigen::Vector2d;

/// A point of the chassis whose ride is measured (a driver's seat): its name
/// (letters, digits, underscores: it names time-series columns) and its
/// position relative to the centre of mass in the chassis frame, m.
struct RidePoint {
  std::string name;
  double x_m = 0, y_m = 0;
};

/// A damper's law as a table: value (N, or N m) against rate (m/s, or
/// rad/s), piecewise linear through its points, which may differ in
/// extension and compression; beyond the first and the last point the end
/// value is held (a clipped or saturating damper) unless `extrapolate`, which
/// continues the end segments. Empty: no damper.
struct RateCurve {
  std::vector<double> rate, value;  ///< rate strictly increasing
  bool extrapolate = false;
  bool empty() const { return rate.empty(); }
  double at(double r) const {
    if (rate.empty()) return 0.0;
    if (rate.size() == 1) return value[0];
    const std::size_t n = rate.size();
    if (!extrapolate) {
      if (r <= rate[0]) return value[0];
      if (r >= rate[n - 1]) return value[n - 1];
    }
    // The segment that holds r (the end segments beyond the ends).
    const std::size_t k = std::clamp<std::size_t>(
        static_cast<std::size_t>(std::upper_bound(rate.begin(), rate.end(), r) - rate.begin()), 1, n - 1);
    const double f = (r - rate[k - 1]) / (rate[k] - rate[k - 1]);
    return value[k - 1] + f * (value[k] - value[k - 1]);
  }
};

/// A translational shock between a wheel centre W and a point A of the
/// chassis: its force along A - W, `force_N` against its extension rate
/// (m/s), positive in extension (the shock then pulls W toward A).
struct Shock {
  Vec2 p_BA_C{0, 0};  ///< A relative to the station's pivot B, chassis frame, m
  RateCurve force_N;
};

/// One road-wheel station's suspension (docs/MODEL.md s18a).
struct StationSuspension {
  double arm_free_angle_rad = 0;     ///< alpha_0: arm angle below +x_C with the bar untwisted
  double torsion_stiffness_Nm_per_rad = 0;   ///< k_tb, > 0
  double torsion_damping_Nms_per_rad = 0;    ///< c_tb, >= 0
  /// Arm stops (0 stiffness: none): a bump stop pushes the wheel back down
  /// with k (alpha_bump - alpha) once alpha < alpha_bump (the wheel has risen
  /// past it); a rebound stop pulls it up with k (alpha - alpha_rebound) once
  /// alpha > alpha_rebound. Their corners are located as events.
  double bump_stop_angle_rad = 0, bump_stop_stiffness_Nm_per_rad = 0;
  double rebound_stop_angle_rad = 0, rebound_stop_stiffness_Nm_per_rad = 0;
  /// A rotary damper at the pivot: its moment (N m, resisting) against the
  /// arm's rate alpha' (rad/s), in addition to c_tb.
  RateCurve rotary_damper_Nm;
  std::optional<Shock> shock;
  /// Full droop: the free angle, or the rebound stop if it comes first.
  double droop_angle_rad() const {
    return rebound_stop_stiffness_Nm_per_rad > 0 ? std::min(arm_free_angle_rad, rebound_stop_angle_rad)
                                                 : arm_free_angle_rad;
  }
};

struct VehicleParams {
  std::string name;
  double chassis_mass_kg = 0;             ///< m_chs, > 0
  double chassis_pitch_inertia_kgm2 = 0;  ///< J about C, > 0 (Table 1 prints kg m^3)
  double gravity_mps2 = 9.81;             ///< g, > 0
  std::vector<RidePoint> ride_points;     ///< "ride_points" (docs/RIDE.md), may be empty

  Vec2 p_CS_C{0, 0};                 ///< sprocket centre (rear, or front: sprocket_at_front)
  double sprocket_radius_m = 0;      ///< R_spr, > 0
  double sprocket_mass_kg = 0;       ///< m_spr, >= 0
  Vec2 p_CI_C{0, 0};                 ///< idler centre (at the other end)
  double idler_radius_m = 0;         ///< R_idr, > 0 (not in the paper)
  double idler_mass_kg = 0;          ///< m_idr, >= 0
  double idler_friction_moment_Nm = 0;  ///< M_idr, >= 0 (eq 12)
  bool sprocket_at_front = false;     ///< from the positions: the sprocket ahead of the pivots

  std::vector<Vec2> p_CB_C;          ///< torsion-bar pivots B_i, rear (i = 1) to front, N >= 2
  double wheel_radius_m = 0;         ///< R_w, > 0
  double wheel_mass_kg = 0;          ///< m_w, > 0
  double arm_length_m = 0;           ///< l_e, > 0
  /// The suspension law of every station that does not give its own
  /// (road_wheels' keys), and each station's own (road_wheels.stations, one
  /// per pivot; empty: all the shared law). law(i) is station i's.
  StationSuspension suspension;
  std::vector<StationSuspension> stations;
  const StationSuspension& law(int wheel) const {
    return stations.empty() ? suspension : stations[static_cast<std::size_t>(wheel)];
  }
  /// Per wheel: +1 a trailing arm (wheel behind its pivot), -1 a leading arm.
  /// The wheel centre is W = B - l_e (sense cos theta, sin theta); alpha and
  /// theta are measured below the chassis axis on the wheel's side, and
  /// theta = alpha + sense psi. Empty: all trailing.
  std::vector<double> arm_sense;
  double arm_mass_kg = 0;            ///< the arm's own mass, its centre of mass mid-arm, >= 0
  double arm_own_inertia_kgm2 = 0;   ///< the arm's own moment of inertia about its pivot, >= 0
  /// Multiplies J_w in both models (1 = eq 5's; < 1 for the convergence study
  /// toward the reduced model's massless wheels in contact), > 0.
  double wheel_inertia_scale = 1;

  double damping_x_Ns_per_m = 0;       ///< c_x, horizontal, >= 0
  double damping_y_Ns_per_m = 0;       ///< c_y, vertical, >= 0
  double damping_pitch_Nms_per_rad = 0;  ///< c_psi, >= 0

  double track_axial_stiffness_N = 0;  ///< K_es (force per unit strain), > 0
  double track_pretension_N = 0;       ///< band tension at rest on flat ground; fixes S_0, > 0
  /// track.tensioner.force_N and axis: the tensioner's push on the idler at
  /// rest, N, along a unit direction of the chassis frame. Given, the
  /// pretension is derived from it by the idler's equilibrium at the static
  /// start-up (calibrate_vehicle, docs/MODEL.md s12); none: pretension given.
  struct TensionerPush {
    double force_N = 0;
    Vec2 axis{-1, 0};
    /// Or the push from the tensioner's spring where the band's own length
    /// puts the idler (track.chain_length_m with the tensioner's preload_N,
    /// free_length_m and length_m): F = preload - k (length + s - free length)
    /// with the idler moved s along the axis from its given position.
    struct Spring {
      double preload_N = 0, stiffness_N_per_m = 0, free_length_m = 0, length_m = 0;
      double chain_length_m = 0;  ///< the band's length along its pin line, inextensible, m
    };
    std::optional<Spring> spring;
  };
  std::optional<TensionerPush> tensioner_push;
  double track_mass_kg = 0;            ///< counted in the weight (at C); the band stays massless
  double road_friction_coefficient = 0;  ///< mu, >= 0
  double friction_slip_speed_mps = 0;    ///< slip speed scale of the regularised Coulomb law, > 0
  /// track.ground_contact: the band's lower run rests on the ground as a taut
  /// string (docs/MODEL.md s8b); false: the paper's straight band.
  bool track_ground_contact = false;
  /// road_wheels.contact: the radial compliance under each road-wheel station
  /// (tyre, track pad and ground in series, docs/MODEL.md s8c); none: rigid.
  struct WheelContact {
    double stiffness_N_per_m = 0;  ///< > 0
    double damping_Ns_per_m = 0;   ///< >= 0
  };
  std::optional<WheelContact> wheel_contact;
  /// hull: the belly, a polyline of points relative to C in the chassis
  /// frame (m), and its contact with the road (docs/MODEL.md s8d): a penalty
  /// law per metre of belly, with friction. None: no hull contact.
  struct Hull {
    std::vector<Vec2> belly_C;
    double stiffness_N_per_m2 = 0;   ///< per metre of belly, > 0
    double damping_Ns_per_m2 = 0;    ///< per metre of belly, >= 0
    double friction_coefficient = 0; ///< >= 0
  };
  std::optional<Hull> hull;

  int wheel_count() const { return static_cast<int>(p_CB_C.size()); }
  double sense(int wheel) const { return arm_sense.empty() ? 1.0 : arm_sense[static_cast<std::size_t>(wheel)]; }
  /// The wheel centre relative to its pivot at chassis-frame arm angle alpha.
  Vec2 arm_vector(int wheel, double alpha_rad) const {
    return -arm_length_m * Vec2{sense(wheel) * std::cos(alpha_rad), std::sin(alpha_rad)};
  }
  /// Eq 1 read with N wheels: m = m_chs + m_idr + m_spr + N (m_w + m_arm) + m_track.
  double total_mass_kg() const {
    return chassis_mass_kg + idler_mass_kg + sprocket_mass_kg +
           wheel_count() * (wheel_mass_kg + arm_mass_kg) + track_mass_kg;
  }
  /// Largest |x| of any part relative to C (m): pivots, sprocket, idler, plus
  /// an arm and a wheel radius.
  double half_length_m() const {
    double extent = std::max(std::abs(p_CS_C.x()), std::abs(p_CI_C.x()));
    for (const Vec2& b : p_CB_C) extent = std::max(extent, std::abs(b.x()));
    return extent + arm_length_m + wheel_radius_m;
  }
  /// J_w = m_w R_w^2 / 2 + m_w l_e^2 (eq 5) plus the arm's own: arm-and-wheel
  /// inertia about the pivot (times wheel_inertia_scale).
  double arm_inertia_kgm2() const {
    return wheel_inertia_scale *
           (wheel_mass_kg * (0.5 * wheel_radius_m * wheel_radius_m + arm_length_m * arm_length_m) +
            arm_own_inertia_kgm2);
  }
  /// Station i's suspension moment on its arm (eq 6 extended, docs/MODEL.md
  /// s18a), N m, counter-clockwise: positive pushes the wheel down (alpha up).
  /// The torsion bar, its stops, its rotary damper and the shock, each a
  /// function of alpha (rad) and its rate (rad/s) alone.
  double suspension_moment_Nm(int wheel, double alpha_rad, double alpha_rate_radps) const;
  /// The power station i's dampers take at that rate, W (>= 0).
  double suspension_dissipation_W(int wheel, double alpha_rad, double alpha_rate_radps) const;
  /// Station i's shock: its length (m) and its extension per radian of alpha
  /// (m/rad) at arm angle alpha.
  std::pair<double, double> shock_length_m(int wheel, double alpha_rad) const;
};

}  // namespace trackride

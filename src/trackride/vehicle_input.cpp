#include "trackride/vehicle_input.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "trackride/band.hpp"
#include "trackride/json_input.hpp"

namespace trackride {
namespace {

void read_chassis(JsonObjectReader c, VehicleParams& v) {
  v.chassis_mass_kg = c.number("mass_kg", Range::kPositive);
  v.chassis_pitch_inertia_kgm2 = c.number("pitch_inertia_kgm2", Range::kPositive);
  c.finish();
}

void read_damping(JsonObjectReader d, VehicleParams& v) {
  v.damping_x_Ns_per_m = d.number("horizontal_Ns_per_m", Range::kNonNegative);
  v.damping_y_Ns_per_m = d.number("vertical_Ns_per_m", Range::kNonNegative);
  v.damping_pitch_Nms_per_rad = d.number("pitch_Nms_per_rad", Range::kNonNegative);
  d.finish();
}

void read_sprocket(JsonObjectReader s, VehicleParams& v) {
  v.p_CS_C = s.point("position_m");
  v.sprocket_radius_m = s.number("radius_m", Range::kPositive);
  v.sprocket_mass_kg = s.number("mass_kg", Range::kNonNegative);
  s.finish();
}

void read_idler(JsonObjectReader i, VehicleParams& v) {
  v.p_CI_C = i.point("position_m");
  v.idler_radius_m = i.number("radius_m", Range::kPositive);
  v.idler_mass_kg = i.number("mass_kg", Range::kNonNegative);
  v.idler_friction_moment_Nm = i.number("friction_moment_Nm", Range::kNonNegative);
  i.finish();
}

Vec2 droop_centre(const VehicleParams& v, std::size_t i) {
  const int wheel = static_cast<int>(i);
  return v.p_CB_C[i] + v.arm_vector(wheel, v.law(wheel).droop_angle_rad());
}

// Arms trailing (the wheel behind its pivot) or leading, all alike or per wheel.
void read_arm_senses(JsonObjectReader& wheels, VehicleParams& v) {
  v.arm_sense.assign(v.p_CB_C.size(), 1.0);
  if (!wheels.has("arms")) return;
  const nlohmann::json& arms = wheels.raw("arms");
  auto sense_of = [&](const nlohmann::json& a) {
    if (a == "trailing") return 1.0;
    if (a == "leading") return -1.0;
    wheels.fail("arms", "must be \"trailing\", \"leading\" or a list of them, one per wheel");
  };
  if (arms.is_array()) {
    if (arms.size() != v.p_CB_C.size()) wheels.fail("arms", "must list one arm per pivot");
    for (std::size_t i = 0; i < arms.size(); ++i) v.arm_sense[i] = sense_of(arms[i]);
  } else {
    v.arm_sense.assign(v.p_CB_C.size(), sense_of(arms));
  }
}

// A damper's table (RateCurve): its rates under `rate_key`, its values under
// `value_key`, "beyond": "hold" (default) or "extrapolate". Rates strictly
// increasing, values non-decreasing and (0, 0) among the points, so that the
// damper takes power at every rate and exerts nothing at rest.
RateCurve read_rate_curve(JsonObjectReader r, const char* rate_key, const char* value_key) {
  RateCurve c;
  c.rate = r.numbers(rate_key);
  c.value = r.numbers(value_key);
  const std::string beyond = r.string_or("beyond", "hold");
  if (beyond != "hold" && beyond != "extrapolate") r.fail("beyond", "must be \"hold\" or \"extrapolate\"");
  c.extrapolate = beyond == "extrapolate";
  r.finish();
  if (c.rate.size() < 2) r.fail(rate_key, "needs at least two points");
  if (c.value.size() != c.rate.size()) r.fail(value_key, "must have one value per rate in " + std::string(rate_key));
  bool origin = false;
  for (std::size_t k = 0; k < c.rate.size(); ++k) {
    if (k > 0 && !(c.rate[k] > c.rate[k - 1])) r.fail(rate_key, "must increase strictly");
    if (k > 0 && !(c.value[k] >= c.value[k - 1]))
      r.fail(value_key, "must not decrease as the rate grows (a damper resists more the faster it moves)");
    origin = origin || (c.rate[k] == 0.0 && c.value[k] == 0.0);
  }
  if (!origin) r.fail(value_key, "must pass through (0, 0): a damper exerts nothing at rest");
  return c;
}

// One station's law: the shared law's keys (road_wheels: required), or a
// station's (road_wheels.stations[i]: each falls back on the shared law).
void read_station_law(JsonObjectReader& r, StationSuspension& s, bool shared) {
  auto number = [&](const char* key, Range range, double fallback) {
    return shared ? r.number(key, range) : r.number_or(key, range, fallback);
  };
  s.torsion_stiffness_Nm_per_rad = number("torsion_stiffness_Nm_per_rad", Range::kPositive, s.torsion_stiffness_Nm_per_rad);
  s.torsion_damping_Nms_per_rad = number("torsion_damping_Nms_per_rad", Range::kNonNegative, s.torsion_damping_Nms_per_rad);
  // The torsion law by its free angle, or by the moment it exerts at an angle
  // (pushing the wheel down): M_pre = k (alpha_0 - alpha_pre).
  if (r.has("torsion_preload")) {
    if (r.has("arm_free_angle_rad"))
      r.fail("torsion_preload", "give either arm_free_angle_rad or torsion_preload, not both");
    auto pre = r.object("torsion_preload");
    const double moment = pre.number("moment_Nm", Range::kAny);
    const double at = pre.number("at_angle_rad", Range::kAny);
    pre.finish();
    s.arm_free_angle_rad = at + moment / s.torsion_stiffness_Nm_per_rad;
  } else if (shared || r.has("arm_free_angle_rad")) {
    s.arm_free_angle_rad = r.number("arm_free_angle_rad", Range::kAny);
  }
  if (r.has("bump_stop")) {
    auto stop = r.object("bump_stop");
    s.bump_stop_angle_rad = stop.number("angle_rad", Range::kAny);
    s.bump_stop_stiffness_Nm_per_rad = stop.number("stiffness_Nm_per_rad", Range::kPositive);
    stop.finish();
  }
  if (r.has("rebound_stop")) {
    auto stop = r.object("rebound_stop");
    s.rebound_stop_angle_rad = stop.number("angle_rad", Range::kAny);
    s.rebound_stop_stiffness_Nm_per_rad = stop.number("stiffness_Nm_per_rad", Range::kPositive);
    stop.finish();
  }
  if (r.has("rotary_damper")) s.rotary_damper_Nm = read_rate_curve(r.object("rotary_damper"), "rate_radps", "moment_Nm");
  if (r.has("shock")) {
    auto shock = r.object("shock");
    Shock k;
    k.p_BA_C = shock.point("chassis_point_from_pivot_m");
    k.force_N = read_rate_curve(shock.object("damper"), "extension_rate_mps", "force_N");
    shock.finish();
    s.shock = k;
  }
  if (s.bump_stop_stiffness_Nm_per_rad > 0 && s.rebound_stop_stiffness_Nm_per_rad > 0 &&
      !(s.bump_stop_angle_rad < s.rebound_stop_angle_rad))
    r.fail("rebound_stop", "angle_rad must exceed bump_stop.angle_rad (no travel left between the stops)");
}

// A station's law that holds: its arm at full droop below the chassis axis
// and above the vertical, its shock of some length there.
void check_station(const JsonObjectReader& r, const VehicleParams& v, int i, bool preload) {
  const StationSuspension& s = v.law(i);
  const double droop_angle = s.droop_angle_rad();
  if (!(droop_angle > 0.0 && droop_angle < 0.5 * std::numbers::pi))
    r.fail(preload ? "torsion_preload" : "arm_free_angle_rad",
           "the arm at full droop must lie in (0, pi/2) below the chassis axis; got " + std::to_string(droop_angle) +
               " rad");
  if (s.shock && !(v.shock_length_m(i, droop_angle).first > 1e-3))
    r.fail("shock", "chassis_point_from_pivot_m is at the wheel centre (the shock has no length at full droop)");
}

void read_road_wheels(JsonObjectReader wheels, VehicleParams& v) {
  v.p_CB_C = wheels.points("pivot_positions_m");
  v.wheel_radius_m = wheels.number("radius_m", Range::kPositive);
  v.wheel_mass_kg = wheels.number("mass_kg", Range::kPositive);
  v.arm_length_m = wheels.number("arm_length_m", Range::kPositive);
  const bool preload = wheels.has("torsion_preload");
  read_station_law(wheels, v.suspension, true);
  read_arm_senses(wheels, v);
  v.arm_mass_kg = wheels.number_or("arm_mass_kg", Range::kNonNegative, 0.0);
  v.arm_own_inertia_kgm2 = wheels.number_or("arm_inertia_about_pivot_kgm2", Range::kNonNegative, 0.0);
  if (wheels.has("contact")) {
    auto contact = wheels.object("contact");
    VehicleParams::WheelContact c;
    c.stiffness_N_per_m = contact.number("stiffness_N_per_m", Range::kPositive);
    c.damping_Ns_per_m = contact.number_or("damping_Ns_per_m", Range::kNonNegative, 0.0);
    contact.finish();
    v.wheel_contact = c;
  }
  // Each station's own law (docs/MODEL.md s18a), the shared one where it gives none.
  std::vector<nlohmann::json> stations;
  if (wheels.has("stations")) {
    const nlohmann::json& list = wheels.raw("stations");
    if (!list.is_array() || list.size() != v.p_CB_C.size())
      wheels.fail("stations", "must list one object per pivot (" + std::to_string(v.p_CB_C.size()) +
                                  "), rear to front");
    stations.assign(list.begin(), list.end());
  }
  wheels.finish();
  for (int i = 0; i < v.wheel_count(); ++i) check_station(wheels, v, i, preload);
  for (std::size_t i = 0; i < stations.size(); ++i) {
    // A station starts from the shared law and replaces what it gives.
    JsonObjectReader r(stations[i], wheels.file(), wheels.path("stations") + "[" + std::to_string(i) + "]");
    v.stations.push_back(v.suspension);
    read_station_law(r, v.stations.back(), false);
    r.finish();
    check_station(r, v, static_cast<int>(i), r.has("torsion_preload"));
  }
}

// An idler tensioner spring, as the track section gives it.
struct Tensioner {
  double stiffness_N_per_m = 0;
  double travel_m = std::numeric_limits<double>::infinity();
};

struct TrackSection {
  double axial_stiffness_N = std::numeric_limits<double>::infinity();  ///< K_es, inf: not given
  std::optional<Tensioner> tensioner;
};

TrackSection read_track(JsonObjectReader track, VehicleParams& v) {
  TrackSection out;
  const bool spring = track.has("chain_length_m");
  const bool push = spring || (track.has("tensioner") && track.raw("tensioner").is_object() &&
                               track.raw("tensioner").contains("force_N"));
  if (push && track.has("pretension_N"))
    track.fail("pretension_N", std::string("give either pretension_N or ") +
                                   (spring ? "chain_length_m and the tensioner's spring" : "tensioner.force_N") +
                                   " (the pretension then follows), not both");
  if (spring && !track.has("tensioner"))
    track.fail("chain_length_m", "needs the tensioner that takes it up (track.tensioner with its preload_N, "
                                 "free_length_m, length_m and axis)");
  if (!push) v.track_pretension_N = track.number("pretension_N", Range::kPositive);
  if (!track.has("axial_stiffness_N") && !track.has("tensioner"))
    track.fail("axial_stiffness_N", "missing (give it, or a tensioner, or both)");
  if (track.has("axial_stiffness_N")) out.axial_stiffness_N = track.number("axial_stiffness_N", Range::kPositive);
  if (track.has("tensioner")) {
    auto t = track.object("tensioner");
    Tensioner ten;
    ten.stiffness_N_per_m = t.number("stiffness_N_per_m", Range::kPositive);
    ten.travel_m = t.number_or("travel_m", Range::kPositive, ten.travel_m);
    if (push) {
      VehicleParams::TensionerPush p;
      if (spring) {
        VehicleParams::TensionerPush::Spring s;
        s.preload_N = t.number("preload_N", Range::kAny);
        s.stiffness_N_per_m = ten.stiffness_N_per_m;
        s.free_length_m = t.number("free_length_m", Range::kPositive);
        s.length_m = t.number("length_m", Range::kPositive);
        s.chain_length_m = track.number("chain_length_m", Range::kPositive);
        p.spring = s;
        // The first guess: the spring's push where the file puts the idler,
        // at least its preload.
        p.force_N = std::max(s.preload_N, s.preload_N - s.stiffness_N_per_m * (s.length_m - s.free_length_m));
        if (!(p.force_N > 0.0)) t.fail("preload_N", "the spring must push the idler (preload_N > 0)");
      } else {
        p.force_N = t.number("force_N", Range::kPositive);
      }
      const Vec2 axis = t.point("axis");
      if (!(axis.norm() > 0.0)) t.fail("axis", "must be a direction (not zero)");
      p.axis = axis.normalized();
      v.tensioner_push = p;
      // The travel check and the band's stiffness take the push's half as
      // the span tension until the start-up derives it.
      v.track_pretension_N = 0.5 * p.force_N;
    }
    t.finish();
    out.tensioner = ten;
  }
  v.road_friction_coefficient = track.number("road_friction_coefficient", Range::kNonNegative);
  v.friction_slip_speed_mps = track.number("friction_slip_speed_mps", Range::kPositive);
  v.track_mass_kg = track.number_or("mass_kg", Range::kNonNegative, 0.0);
  v.track_ground_contact = track.boolean_or("ground_contact", false);
  track.finish();
  return out;
}

// The band's compliance (eq 13): its own K_es, an idler tensioner spring, or
// both in series. A tensioner of stiffness k_t pulled by the two spans at the
// idler (about 2T) gives way 2T / k_t, which lengthens the loop twice that:
// as a band stiffness, K = S k_t / 4 (S the loop at full droop).
double band_stiffness_N(const VehicleParams& v, const TrackSection& track, const std::string& file,
                        const std::string& track_key) {
  double k_tensioner = std::numeric_limits<double>::infinity();
  if (track.tensioner) {
    const std::string key = track_key + ".tensioner";
    std::vector<Circle> circles(v.p_CB_C.size() + 2);
    set_end_circles(v, circles);
    for (std::size_t i = 0; i < v.p_CB_C.size(); ++i) circles[i + 1] = {droop_centre(v, i), v.wheel_radius_m};
    BandPath band;
    band.resize(circles.size());
    if (!compute_band_path(circles, band)) throw InputError(file, key, "the band has no path round the wheels");
    const double k_t = track.tensioner->stiffness_N_per_m;
    k_tensioner = band.total_m * k_t / 4.0;
    const double give = 2.0 * v.track_pretension_N / k_t;
    if (give >= track.tensioner->travel_m)
      throw InputError(file, key, "no travel left: the pretension compresses it by " + std::to_string(give) +
                                      " m of its " + std::to_string(track.tensioner->travel_m) + " m travel");
  }
  return 1.0 / (1.0 / track.axial_stiffness_N + 1.0 / k_tensioner);
}

std::string dotted(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

}  // namespace

void validate_layout(const VehicleParams& v, const std::string& file, const std::string& prefix) {
  auto fail = [&](const std::string& key, const std::string& problem) {
    throw InputError(file, dotted(prefix, key), problem);
  };
  if (v.p_CB_C.size() < 2) fail("road_wheels.pivot_positions_m", "needs at least 2 road wheels");
  for (std::size_t i = 1; i < v.p_CB_C.size(); ++i)
    if (!(v.p_CB_C[i].x() > v.p_CB_C[i - 1].x()))
      fail("road_wheels.pivot_positions_m", "pivots must be listed rear to front with increasing x");
  // The sprocket at one end of the running gear, the idler at the other.
  const double rear = v.p_CB_C.front().x(), front = v.p_CB_C.back().x();
  if (!(v.p_CS_C.x() < rear || v.p_CS_C.x() > front))
    fail("sprocket.position_m", "the sprocket must be behind the rearmost pivot or ahead of the frontmost");
  if (v.sprocket_at_front ? !(v.p_CI_C.x() < rear) : !(v.p_CI_C.x() > front))
    fail("idler.position_m", std::string("the idler must be at the other end from the sprocket: ") +
                                 (v.sprocket_at_front ? "behind the rearmost pivot" : "ahead of the frontmost pivot"));
  // Circles the band cannot wrap, judged with every arm at full droop.
  // Overlapping circles are legal (Table 1's own wheels overlap).
  auto inside = [](const Vec2& a, double ra, const Vec2& b, double rb) {
    return (a - b).norm() + std::min(ra, rb) <= std::max(ra, rb);
  };
  for (std::size_t i = 0; i < v.p_CB_C.size(); ++i) {
    const Vec2 w = droop_centre(v, i);
    const std::string which = "wheel " + std::to_string(i + 1);
    if (inside(w, v.wheel_radius_m, v.p_CS_C, v.sprocket_radius_m))
      fail("road_wheels.pivot_positions_m", which + " lies wholly inside the sprocket or contains it: the band cannot wrap both");
    if (inside(w, v.wheel_radius_m, v.p_CI_C, v.idler_radius_m))
      fail("road_wheels.pivot_positions_m", which + " lies wholly inside the idler or contains it: the band cannot wrap both");
    if (i > 0 && !(w.x() > droop_centre(v, i - 1).x()))
      fail("road_wheels.pivot_positions_m", which + " is not ahead of wheel " + std::to_string(i) +
                                                " at full droop: the band must meet the wheels rear to front");
  }
  const double lowest_end = std::min(v.p_CS_C.y() - v.sprocket_radius_m, v.p_CI_C.y() - v.idler_radius_m);
  for (std::size_t i = 0; i < v.p_CB_C.size(); ++i) {
    const double bottom = droop_centre(v, i).y() - v.wheel_radius_m;
    if (bottom >= lowest_end)
      fail("road_wheels.arm_free_angle_rad", "wheel " + std::to_string(i + 1) +
                                                 " cannot reach the ground: at full droop its bottom (" +
                                                 std::to_string(bottom) + " m) is not below the sprocket's and the idler's");
  }
}

// "ride_points": [{"name": "driver", "position_m": [x, y]}, ...].
std::vector<RidePoint> read_ride_points(JsonObjectReader& top) {
  std::vector<RidePoint> out;
  if (!top.has("ride_points")) return out;
  const nlohmann::json& list = top.raw("ride_points");
  if (!list.is_array()) top.fail("ride_points", "must be an array of {\"name\", \"position_m\"} objects");
  if (list.size() > 16) top.fail("ride_points", "more than 16 points");
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::string key = "ride_points[" + std::to_string(k) + "]";
    if (!list[k].is_object()) top.fail(key, "must be an object {\"name\", \"position_m\"}");
    JsonObjectReader point(list[k], top.file(), top.path(key));
    RidePoint p;
    p.name = point.string("name");
    if (p.name.empty() || p.name.size() > 32 ||
        p.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") != std::string::npos)
      point.fail("name", "must be 1 to 32 letters, digits or underscores (it names time-series columns)");
    for (const RidePoint& q : out)
      if (q.name == p.name) point.fail("name", "\"" + p.name + "\" is given twice");
    const Vec2 r = point.point("position_m");
    if (!(r.norm() < 100.0)) point.fail("position_m", "must be within 100 m of the centre of mass");
    p.x_m = r.x();
    p.y_m = r.y();
    point.finish();
    out.push_back(p);
  }
  return out;
}

namespace {

// The hull's belly and its contact law (docs/MODEL.md s8d).
VehicleParams::Hull read_hull(JsonObjectReader h) {
  VehicleParams::Hull hull;
  hull.belly_C = h.points("belly_m");
  hull.stiffness_N_per_m2 = h.number("stiffness_N_per_m2", Range::kPositive);
  hull.damping_Ns_per_m2 = h.number_or("damping_Ns_per_m2", Range::kNonNegative, 0.0);
  hull.friction_coefficient = h.number_or("friction_coefficient", Range::kNonNegative, 0.5);
  h.finish();
  if (hull.belly_C.size() < 2) h.fail("belly_m", "needs at least two points (a polyline in the chassis frame)");
  for (std::size_t k = 1; k < hull.belly_C.size(); ++k)
    if (!((hull.belly_C[k] - hull.belly_C[k - 1]).norm() > 1e-3))
      h.fail("belly_m", "point " + std::to_string(k) + " repeats the one before it (segments must be over 1 mm long)");
  return hull;
}

}  // namespace

VehicleParams read_vehicle(const nlohmann::json& object, const std::string& file,
                           const std::string& prefix) {
  VehicleParams v;
  JsonObjectReader top(object, file, prefix);
  v.name = top.string_or("name", "");
  v.gravity_mps2 = top.number_or("gravity_mps2", Range::kPositive, 9.81);
  v.ride_points = read_ride_points(top);
  read_chassis(top.object("chassis"), v);
  read_damping(top.object("damping"), v);
  read_sprocket(top.object("sprocket"), v);
  read_idler(top.object("idler"), v);
  read_road_wheels(top.object("road_wheels"), v);
  v.sprocket_at_front = !v.p_CB_C.empty() && v.p_CS_C.x() > v.p_CB_C.back().x();
  validate_layout(v, file, prefix);
  if (top.has("hull")) v.hull = read_hull(top.object("hull"));
  const TrackSection track = read_track(top.object("track"), v);
  v.track_axial_stiffness_N = band_stiffness_N(v, track, file, dotted(prefix, "track"));
  if (!(v.track_pretension_N < v.track_axial_stiffness_N))
    throw InputError(file, dotted(prefix, "track.pretension_N"), "must be below the band's stiffness (strain < 1)");
  top.finish();
  return v;
}

}  // namespace trackride

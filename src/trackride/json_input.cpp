#include "trackride/json_input.hpp"

#include "trackride/band.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

namespace trackride {
namespace {

std::string describe(const nlohmann::json& v) {
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 40) + "..." : s;
}

}  // namespace

JsonObjectReader::JsonObjectReader(const nlohmann::json& object, std::string file,
                                   std::string prefix)
    : object_(object), file_(std::move(file)), prefix_(std::move(prefix)) {
  if (!object_.is_object()) throw InputError(file_, prefix_, "must be a JSON object");
}

std::string JsonObjectReader::path(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void JsonObjectReader::fail(const std::string& key, const std::string& problem) const {
  throw InputError(file_, path(key), problem);
}

// A null value (`--set key=null`) counts as absent.
bool JsonObjectReader::has(const std::string& key) const {
  return object_.contains(key) && !object_.at(key).is_null();
}

const nlohmann::json& JsonObjectReader::get(const std::string& key) {
  if (!has(key)) fail(key, "missing");
  used_.insert(key);
  return object_.at(key);
}

const nlohmann::json& JsonObjectReader::raw(const std::string& key) { return get(key); }

double JsonObjectReader::number(const std::string& key, Range range) {
  const nlohmann::json& v = get(key);
  if (!v.is_number()) fail(key, "must be a number, got " + describe(v));
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(key, "must be finite");
  if (range == Range::kPositive && !(x > 0.0)) fail(key, "must be > 0, got " + describe(v));
  if (range == Range::kNonNegative && !(x >= 0.0)) fail(key, "must be >= 0, got " + describe(v));
  return x;
}

double JsonObjectReader::number_or(const std::string& key, Range range, double fallback) {
  return has(key) ? number(key, range) : fallback;
}

std::string JsonObjectReader::string(const std::string& key) {
  const nlohmann::json& v = get(key);
  if (!v.is_string()) fail(key, "must be a string, got " + describe(v));
  return v.get<std::string>();
}

std::string JsonObjectReader::string_or(const std::string& key, const std::string& fallback) {
  return has(key) ? string(key) : fallback;
}

std::vector<double> JsonObjectReader::numbers(const std::string& key) {
  const nlohmann::json& v = get(key);
  if (!v.is_array()) fail(key, "must be an array of numbers");
  std::vector<double> out;
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!v[k].is_number() || !std::isfinite(v[k].get<double>()))
      fail(key, "element " + std::to_string(k + 1) + " must be a finite number");
    out.push_back(v[k].get<double>());
  }
  return out;
}

Vec2 JsonObjectReader::point(const std::string& key) {
  const std::vector<double> xy = numbers(key);
  if (xy.size() != 2) fail(key, "must be [x, y]");
  return {xy[0], xy[1]};
}

std::vector<Vec2> JsonObjectReader::points(const std::string& key) {
  const nlohmann::json& v = get(key);
  if (!v.is_array()) fail(key, "must be an array of [x, y] pairs");
  std::vector<Vec2> out;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const auto& e = v[k];
    if (!e.is_array() || e.size() != 2 || !e[0].is_number() || !e[1].is_number() ||
        !std::isfinite(e[0].get<double>()) || !std::isfinite(e[1].get<double>()))
      fail(key, "element " + std::to_string(k + 1) + " must be [x, y] of finite numbers");
    out.emplace_back(e[0].get<double>(), e[1].get<double>());
  }
  return out;
}

JsonObjectReader JsonObjectReader::object(const std::string& key) {
  return JsonObjectReader(get(key), file_, path(key));
}

void JsonObjectReader::finish() const {
  for (const auto& item : object_.items())
    if (!used_.count(item.key()) && !item.value().is_null() && (item.key().empty() || item.key()[0] != '_'))
      fail(item.key(), "unknown key");
}

nlohmann::json parse_json_file(const std::string& path) {
  // A device or a pipe (/dev/zero, /dev/stdin) could be read forever.
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    throw InputError(path, "", "not a regular file");
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    const auto pos = what.find("parse error");
    throw InputError(path, "", "malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
  }
}

VehicleParams read_vehicle(const nlohmann::json& object, const std::string& file,
                           const std::string& prefix) {
  VehicleParams v;
  JsonObjectReader top(object, file, prefix);
  v.name = top.string_or("name", "");
  v.gravity_mps2 = top.number_or("gravity_mps2", Range::kPositive, 9.81);
  {
    auto c = top.object("chassis");
    v.chassis_mass_kg = c.number("mass_kg", Range::kPositive);
    v.chassis_pitch_inertia_kgm2 = c.number("pitch_inertia_kgm2", Range::kPositive);
    c.finish();
  }
  {
    auto d = top.object("damping");
    v.damping_x_Ns_per_m = d.number("horizontal_Ns_per_m", Range::kNonNegative);
    v.damping_y_Ns_per_m = d.number("vertical_Ns_per_m", Range::kNonNegative);
    v.damping_pitch_Nms_per_rad = d.number("pitch_Nms_per_rad", Range::kNonNegative);
    d.finish();
  }
  auto sprocket = top.object("sprocket");
  v.p_CS_C = sprocket.point("position_m");
  v.sprocket_radius_m = sprocket.number("radius_m", Range::kPositive);
  v.sprocket_mass_kg = sprocket.number("mass_kg", Range::kNonNegative);
  sprocket.finish();
  auto idler = top.object("idler");
  v.p_CI_C = idler.point("position_m");
  v.idler_radius_m = idler.number("radius_m", Range::kPositive);
  v.idler_mass_kg = idler.number("mass_kg", Range::kNonNegative);
  v.idler_friction_moment_Nm = idler.number("friction_moment_Nm", Range::kNonNegative);
  idler.finish();
  auto wheels = top.object("road_wheels");
  v.p_CB_C = wheels.points("pivot_positions_m");
  v.wheel_radius_m = wheels.number("radius_m", Range::kPositive);
  v.wheel_mass_kg = wheels.number("mass_kg", Range::kPositive);
  v.arm_length_m = wheels.number("arm_length_m", Range::kPositive);
  v.torsion_stiffness_Nm_per_rad = wheels.number("torsion_stiffness_Nm_per_rad", Range::kPositive);
  v.torsion_damping_Nms_per_rad = wheels.number("torsion_damping_Nms_per_rad", Range::kNonNegative);
  // The torsion law by its free angle, or by the moment it exerts at an angle
  // (pushing the wheel down): M_pre = k (alpha_0 - alpha_pre).
  if (wheels.has("torsion_preload")) {
    if (wheels.has("arm_free_angle_rad"))
      wheels.fail("torsion_preload", "give either arm_free_angle_rad or torsion_preload, not both");
    auto pre = wheels.object("torsion_preload");
    const double moment = pre.number("moment_Nm", Range::kAny);
    const double at = pre.number("at_angle_rad", Range::kAny);
    pre.finish();
    v.arm_free_angle_rad = at + moment / v.torsion_stiffness_Nm_per_rad;
  } else {
    v.arm_free_angle_rad = wheels.number("arm_free_angle_rad", Range::kAny);
  }
  // Arms trailing (the wheel behind its pivot) or leading, all alike or per wheel.
  v.arm_sense.assign(v.p_CB_C.size(), 1.0);
  if (wheels.has("arms")) {
    const nlohmann::json& arms = wheels.raw("arms");
    auto sense_of = [&](const nlohmann::json& a) {
      if (a == "trailing") return 1.0;
      if (a == "leading") return -1.0;
      wheels.fail("arms", "must be \"trailing\", \"leading\" or a list of them, one per wheel");
      return 0.0;
    };
    if (arms.is_array()) {
      if (arms.size() != v.p_CB_C.size()) wheels.fail("arms", "must list one arm per pivot");
      for (std::size_t i = 0; i < arms.size(); ++i) v.arm_sense[i] = sense_of(arms[i]);
    } else {
      v.arm_sense.assign(v.p_CB_C.size(), sense_of(arms));
    }
  }
  v.arm_mass_kg = wheels.number_or("arm_mass_kg", Range::kNonNegative, 0.0);
  v.arm_own_inertia_kgm2 = wheels.number_or("arm_inertia_about_pivot_kgm2", Range::kNonNegative, 0.0);
  for (const char* which : {"bump_stop", "rebound_stop"}) {
    if (!wheels.has(which)) continue;
    auto stop = wheels.object(which);
    const double angle = stop.number("angle_rad", Range::kAny);
    const double k = stop.number("stiffness_Nm_per_rad", Range::kPositive);
    stop.finish();
    if (std::string(which) == "bump_stop") {
      v.bump_stop_angle_rad = angle;
      v.bump_stop_stiffness_Nm_per_rad = k;
    } else {
      v.rebound_stop_angle_rad = angle;
      v.rebound_stop_stiffness_Nm_per_rad = k;
    }
  }
  wheels.finish();
  if (v.bump_stop_stiffness_Nm_per_rad > 0 && v.rebound_stop_stiffness_Nm_per_rad > 0 &&
      !(v.bump_stop_angle_rad < v.rebound_stop_angle_rad))
    wheels.fail("rebound_stop", "angle_rad must exceed bump_stop.angle_rad (no travel left between the stops)");
  if (v.p_CB_C.size() < 2) wheels.fail("pivot_positions_m", "needs at least 2 road wheels");
  for (std::size_t i = 1; i < v.p_CB_C.size(); ++i)
    if (!(v.p_CB_C[i].x() > v.p_CB_C[i - 1].x()))
      wheels.fail("pivot_positions_m", "pivots must be listed rear to front with increasing x");
  // Full droop: the free angle, or the rebound stop if it comes first.
  const double droop_angle = v.rebound_stop_stiffness_Nm_per_rad > 0
                                 ? std::min(v.arm_free_angle_rad, v.rebound_stop_angle_rad)
                                 : v.arm_free_angle_rad;
  if (!(droop_angle > 0.0 && droop_angle < 0.5 * std::numbers::pi))
    wheels.fail(wheels.has("torsion_preload") ? "torsion_preload" : "arm_free_angle_rad",
                "the arm at full droop must lie in (0, pi/2) below the chassis axis; got " +
                    std::to_string(droop_angle) + " rad");
  // The sprocket at one end of the running gear, the idler at the other.
  const double rear = v.p_CB_C.front().x(), front = v.p_CB_C.back().x();
  v.sprocket_at_front = v.p_CS_C.x() > front;
  if (!(v.p_CS_C.x() < rear || v.sprocket_at_front))
    sprocket.fail("position_m", "the sprocket must be behind the rearmost pivot or ahead of the frontmost");
  if (v.sprocket_at_front ? !(v.p_CI_C.x() < rear) : !(v.p_CI_C.x() > front))
    idler.fail("position_m", std::string("the idler must be at the other end from the sprocket: ") +
                                 (v.sprocket_at_front ? "behind the rearmost pivot" : "ahead of the frontmost pivot"));
  // Circles the band cannot wrap, judged with every arm at its free angle
  // (full droop). Overlapping circles are legal (Table 1's own wheels overlap).
  auto inside = [](const Vec2& a, double ra, const Vec2& b, double rb) {
    return (a - b).norm() + std::min(ra, rb) <= std::max(ra, rb);
  };
  const double sprocket_bottom = v.p_CS_C.y() - v.sprocket_radius_m;
  const double idler_bottom = v.p_CI_C.y() - v.idler_radius_m;
  auto droop = [&](std::size_t i) -> Vec2 { return v.p_CB_C[i] + v.arm_vector(static_cast<int>(i), droop_angle); };
  for (std::size_t i = 0; i < v.p_CB_C.size(); ++i) {
    const Vec2 w = droop(i);
    const std::string which = "wheel " + std::to_string(i + 1);
    if (inside(w, v.wheel_radius_m, v.p_CS_C, v.sprocket_radius_m))
      wheels.fail("pivot_positions_m", which + " lies wholly inside the sprocket or contains it: the band cannot wrap both");
    if (inside(w, v.wheel_radius_m, v.p_CI_C, v.idler_radius_m))
      wheels.fail("pivot_positions_m", which + " lies wholly inside the idler or contains it: the band cannot wrap both");
    if (i > 0 && !(w.x() > droop(i - 1).x()))
      wheels.fail("pivot_positions_m", which + " is not ahead of wheel " + std::to_string(i) +
                                           " at full droop: the band must meet the wheels rear to front");
  }
  for (std::size_t i = 0; i < v.p_CB_C.size(); ++i) {
    const double bottom = droop(i).y() - v.wheel_radius_m;
    if (bottom >= std::min(sprocket_bottom, idler_bottom))
      wheels.fail("arm_free_angle_rad", "wheel " + std::to_string(i + 1) +
                                            " cannot reach the ground: at full droop its bottom (" +
                                            std::to_string(bottom) + " m) is not below the sprocket's and the idler's");
  }
  auto track = top.object("track");
  v.track_pretension_N = track.number("pretension_N", Range::kPositive);
  // The band's compliance (eq 13): its own K_es, an idler tensioner spring, or
  // both in series. A tensioner of stiffness k_t pulled by the two spans at
  // the idler (about 2T) gives way 2T / k_t, which lengthens the loop twice
  // that: as a band stiffness, K = S k_t / 4 (S the loop at full droop).
  if (!track.has("axial_stiffness_N") && !track.has("tensioner"))
    track.fail("axial_stiffness_N", "missing (give it, or a tensioner, or both)");
  const double k_es = track.has("axial_stiffness_N") ? track.number("axial_stiffness_N", Range::kPositive)
                                                      : std::numeric_limits<double>::infinity();
  double k_tensioner = std::numeric_limits<double>::infinity();
  if (track.has("tensioner")) {
    auto t = track.object("tensioner");
    const double k_t = t.number("stiffness_N_per_m", Range::kPositive);
    const double travel = t.number_or("travel_m", Range::kPositive, std::numeric_limits<double>::infinity());
    t.finish();
    std::vector<Circle> circles(v.p_CB_C.size() + 2);
    set_end_circles(v, circles);
    for (std::size_t i = 0; i < v.p_CB_C.size(); ++i) circles[i + 1] = {droop(i), v.wheel_radius_m};
    BandPath band;
    band.resize(circles.size());
    if (!compute_band_path(circles, band)) track.fail("tensioner", "the band has no path round the wheels");
    k_tensioner = band.total_m * k_t / 4.0;
    const double give = 2.0 * v.track_pretension_N / k_t;
    if (give >= travel)
      track.fail("tensioner", "no travel left: the pretension compresses it by " + std::to_string(give) +
                                  " m of its " + std::to_string(travel) + " m travel");
  }
  v.track_axial_stiffness_N = 1.0 / (1.0 / k_es + 1.0 / k_tensioner);
  v.road_friction_coefficient = track.number("road_friction_coefficient", Range::kNonNegative);
  v.friction_slip_speed_mps = track.number("friction_slip_speed_mps", Range::kPositive);
  v.track_mass_kg = track.number_or("mass_kg", Range::kNonNegative, 0.0);
  track.finish();
  if (!(v.track_pretension_N < v.track_axial_stiffness_N))
    track.fail("pretension_N", "must be below the band's stiffness (strain < 1)");
  top.finish();
  return v;
}

}  // namespace trackride

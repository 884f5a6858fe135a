#include "trackride/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "trackride/calibration.hpp"
#include "trackride/json_input.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/terrain.hpp"
#include "trackride/vehicle_input.hpp"

namespace trackride {
namespace {

namespace fs = std::filesystem;

// Sets `dotted` in `root`, creating intermediate objects.
void apply_override(nlohmann::json& root, const std::string& assignment, const std::string& file) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(file, "--set " + assignment, "expected key=value");
  try {
    (void)nlohmann::json(assignment).dump();  // JSON strings must be UTF-8; files are checked by the parser
  } catch (const nlohmann::json::type_error&) {
    throw InputError(file, "--set", "not valid UTF-8 text");
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  const std::optional<nlohmann::json> parsed = try_parse_json_text(text, file + ": --set " + key);
  const nlohmann::json value = parsed ? *parsed : nlohmann::json(text);
  nlohmann::json* node = &root;
  std::stringstream parts(key);
  std::string part, walked;
  std::vector<std::string> names;
  while (std::getline(parts, part, '.')) names.push_back(part);
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (names[k].empty()) throw InputError(file, key, "empty component in --set key");
    if (node->is_null()) *node = nlohmann::json::object();
    if (!node->is_object())
      throw InputError(file, key, "--set: '" + walked + "' is not an object");
    walked += (walked.empty() ? "" : ".") + names[k];
    node = &(*node)[names[k]];
  }
  *node = value;
}

bool overrides_under(const std::vector<std::string>& overrides, const std::string& prefix) {
  for (const auto& o : overrides)
    if (o.rfind(prefix + ".", 0) == 0) return true;
  return false;
}

}  // namespace

const char* model_name(ModelKind model) { return model == ModelKind::kFull ? "full" : "reduced"; }

std::shared_ptr<const std::string> InputFiles::read(const std::string& path, const std::string& kind) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (const auto held = files_.find(path); held != files_.end()) return held->second;
  std::ifstream in = open_input_file(path, kind);
  auto bytes = std::make_shared<const std::string>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  files_.emplace(path, bytes);
  return bytes;
}

void read_profile_csv(const std::string& path, std::vector<double>& x_m, std::vector<double>& y_m) {
  // A device or a pipe (/dev/zero, /dev/stdin) could be read forever.
  if (!fs::is_regular_file(path)) throw InputError(path, "", "not a regular file (cannot open profile file)");
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open profile file");
  read_profile_csv(in, path, x_m, y_m);
}

void read_profile_csv(std::istream& in, const std::string& path, std::vector<double>& x_m,
                      std::vector<double>& y_m) {
  std::string line;
  std::size_t line_no = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 byte-order mark
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      if (line != "x_m,y_m") throw InputError(path, "line " + std::to_string(line_no), "expected header x_m,y_m");
      header = true;
      continue;
    }
    std::istringstream row(line);
    double x, y;
    char comma;
    std::string rest;
    if (!(row >> x >> comma >> y) || comma != ',' || (row >> rest) || !std::isfinite(x) ||
        !std::isfinite(y))
      throw InputError(path, "line " + std::to_string(line_no), "expected two finite numbers x_m,y_m");
    if (!x_m.empty() && !(x > x_m.back()))
      throw InputError(path, "line " + std::to_string(line_no), "x_m is not strictly increasing");
    x_m.push_back(x);
    y_m.push_back(y);
  }
  if (!header) throw InputError(path, "", "empty profile (expected header x_m,y_m)");
  if (x_m.size() < 2) throw InputError(path, "", "a profile needs at least 2 points");
}

namespace {
// A random road's "seed": a whole number up to 2^53 (exact in JSON's doubles).
std::uint64_t read_seed(JsonObjectReader& r) {
  const double seed = r.number("seed", Range::kNonNegative);
  if (!(seed <= 9007199254740992.0) || seed != std::floor(seed)) r.fail("seed", "must be a whole number up to 2^53");
  return static_cast<std::uint64_t>(seed);
}

// A random road's generation, its parameters checked where they were read:
// anything the generator still refuses is named as the road's.
template <class Generate>
void generated(JsonObjectReader& r, Generate&& generate) {
  try {
    generate();
  } catch (const std::invalid_argument& e) {
    r.fail("type", e.what());
  }
}

// A random road's "start_m": near enough to 0 that its 5 cm points stay
// apart (at 1e17 m they are all one double).
double read_random_road_start(JsonObjectReader& r) {
  const double start_m = r.number_or("start_m", Range::kAny, 0.0);
  if (!(std::abs(start_m) <= 1e8)) r.fail("start_m", "must be within +-1e8 m (beyond, the profile's 5 cm points are not apart)");
  return start_m;
}
}  // namespace

std::shared_ptr<const Road> read_road(const nlohmann::json& object, const std::string& file,
                                      const std::string& base_dir, const std::atomic<int>* stop,
                                      const InputFiles* files) {
  JsonObjectReader r(object, file, "road");
  const std::string type = r.string("type");
  std::shared_ptr<const Road> road;
  if (type == "flat") {
    road = std::make_shared<FlatRoad>(r.number_or("height_m", Range::kAny, 0.0));
  } else if (type == "sine") {
    road = std::make_shared<SineRoad>(r.number("amplitude_m", Range::kNonNegative),
                                      r.number("frequency_per_m", Range::kPositive));
  } else if (type == "pit") {
    road = std::make_shared<PitRoad>(r.number("depth_m", Range::kNonNegative),
                                     r.number("sigma2_m2", Range::kPositive),
                                     r.number("center_m", Range::kAny));
  } else if (type == "profile") {
    const std::string interp = r.string_or("interpolation", "cubic");
    if (interp != "cubic" && interp != "linear" && interp != "spline")
      r.fail("interpolation", "must be \"cubic\", \"spline\" or \"linear\", got \"" + interp.substr(0, 16) + "\"");
    std::vector<double> x, y;
    if (r.has("file")) {
      std::string f = r.string("file");
      if (fs::path(f).is_relative()) f = (fs::path(base_dir) / f).string();
      if (files) {
        std::istringstream bytes(*files->read(f, "profile file"));
        read_profile_csv(bytes, f, x, y);
      } else {
        read_profile_csv(f, x, y);
      }
    } else {
      x = r.numbers("x_m");
      y = r.numbers("y_m");
      if (x.size() != y.size()) r.fail("y_m", "must have as many points as x_m");
      if (x.size() < 2) r.fail("x_m", "a profile needs at least 2 points");
      for (std::size_t k = 1; k < x.size(); ++k)
        if (!(x[k] > x[k - 1]))
          r.fail("x_m", "not strictly increasing at point " + std::to_string(k + 1));
    }
    road = std::make_shared<ProfileRoad>(std::move(x), std::move(y),
                                         interp == "linear"   ? ProfileRoad::Interpolation::kLinear
                                         : interp == "spline" ? ProfileRoad::Interpolation::kSpline
                                                              : ProfileRoad::Interpolation::kCubic);
  } else if (type == "half_round") {
    road = std::make_shared<HalfRoundRoad>(r.number("height_m", Range::kPositive), r.number("center_m", Range::kAny));
  } else if (type == "rms_course") {
    // Rated by the RMS of its heights, waves of 0.3-10 m by default (docs/RIDE.md §3).
    RmsCourseSpec course;
    course.rms_m = 0.0254 * r.number("rms_in", Range::kPositive);
    if (!(course.rms_m <= 1.0)) r.fail("rms_in", "must be at most 39 in (1 m)");
    course.seed = read_seed(r);
    course.shortest_wave_m = r.number_or("shortest_wave_m", Range::kPositive, course.shortest_wave_m);
    course.longest_wave_m = r.number_or("longest_wave_m", Range::kPositive, course.longest_wave_m);
    if (!(course.shortest_wave_m >= 0.1)) r.fail("shortest_wave_m", "must be at least 0.1 m (twice the profile's spacing)");
    if (!(course.longest_wave_m > course.shortest_wave_m && course.longest_wave_m <= 1000.0))
      r.fail("longest_wave_m", "must exceed shortest_wave_m, at most 1000 m");
    const std::string spectrum = r.string_or("spectrum", "minus2");
    if (spectrum == "krc") {
      course.spectrum = RmsCourseSpectrum::kKrc;
      if (!(course.shortest_wave_m >= kKrcShortestWave_m)) r.fail("shortest_wave_m", "must be at least 0.3 m with the KRC shape (its shortest octave)");
      if (!(course.longest_wave_m <= kKrcLongestWave_m)) r.fail("longest_wave_m", "must be at most 38.4 m with the KRC shape (its longest octave)");
    } else if (spectrum != "minus2") {
      r.fail("spectrum", "must be \"minus2\" (a -2 slope) or \"krc\" (the KRC lanes' octave bands), got \"" + spectrum.substr(0, 16) + "\"");
    }
    course.length_m = r.number("length_m", Range::kPositive);
    const double shortest = 2.0 * Iso8608Spec().fade_m + course.longest_wave_m;
    if (!(course.length_m >= shortest && course.length_m <= 1e5))
      r.fail("length_m", "must be from " + std::to_string(static_cast<int>(std::ceil(shortest))) +
                             " m (two 5 m fades and the longest wave) to 100 km");
    course.start_m = read_random_road_start(r);
    // The band must hold at least one of the course's frequencies, 1 /
    // length_m apart (0.1 to 0.1000001 m gave none, and a NaN scale).
    if (!(1.0 / course.shortest_wave_m - 1.0 / course.longest_wave_m >= 1.0 / course.length_m))
      r.fail("longest_wave_m", "the band of waves from shortest_wave_m to it holds none of the course's frequencies, "
                               "which are 1 / length_m apart: widen the band or lengthen the course");
    course.stop = stop;
    std::vector<double> x, y;
    generated(r, [&] { rms_course_profile(course, x, y); });
    // A band-limited random profile: the C2 spline, so that the wheel
    // inertia meets no curvature jump at its 5 cm points (MODEL.md s3).
    road = std::make_shared<ProfileRoad>(std::move(x), std::move(y), ProfileRoad::Interpolation::kSpline);
  } else if (type == "iso8608") {
    Iso8608Spec spec;
    if (r.has("class") == r.has("gd_n0_m3")) {
      r.fail("class", "give either \"class\" (A to H) or \"gd_n0_m3\"");
    } else if (r.has("class")) {
      const std::string c = r.string("class");
      if (c.size() != 1 || c[0] < 'A' || c[0] > 'H') r.fail("class", "must be one of A to H, got \"" + c.substr(0, 8) + "\"");
      spec.gd_n0_m3 = iso8608_class_gd_m3(c[0]);
    } else {
      spec.gd_n0_m3 = r.number("gd_n0_m3", Range::kPositive);
    }
    spec.waviness = r.number_or("waviness", Range::kNonNegative, spec.waviness);
    if (!(spec.waviness <= 5.0)) r.fail("waviness", "must be at most 5");
    spec.seed = read_seed(r);
    spec.length_m = r.number("length_m", Range::kPositive);
    if (!(spec.length_m >= 2.0 * spec.fade_m && spec.length_m <= 1e5)) r.fail("length_m", "must be from 10 m to 100 km");
    spec.start_m = read_random_road_start(r);
    spec.stop = stop;
    std::vector<double> x, y;
    generated(r, [&] { iso8608_profile(spec, x, y); });
    road = std::make_shared<ProfileRoad>(std::move(x), std::move(y), ProfileRoad::Interpolation::kSpline);
  } else {
    r.fail("type", "unknown road type \"" + type + "\" (flat, sine, pit, profile, half_round, iso8608, rms_course)");
  }
  r.finish();
  return road;
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides,
                       const std::atomic<int>* stop) {
  return scenario_from_json(parse_json_file(path), path, fs::path(path).parent_path().string(), overrides, stop);
}

Scenario scenario_from_text(const std::string& json_text, const std::string& path,
                            const std::string& base_dir, const std::vector<std::string>& overrides,
                            const std::atomic<int>* stop, ScenarioReuse* reuse, const InputFiles* files) {
  return scenario_from_json(parse_json_text(json_text, path), path, base_dir, overrides, stop, reuse, files);
}

namespace {

// The vehicle file inlined and the overrides applied; `vehicle_file` and
// `vehicle_prefix` say where the vehicle's keys are, for messages.
nlohmann::json expand(nlohmann::json root, const std::string& path, const std::string& base_dir,
                      const std::vector<std::string>& overrides, const InputFiles* files, std::string& vehicle_file,
                      std::string& vehicle_prefix) {
  if (!root.is_object()) throw InputError(path, "", "must be a JSON object");
  // A vehicle given as a file is inlined before overrides reach into it.
  vehicle_file = path;
  vehicle_prefix = "vehicle";
  for (const auto& o : overrides)
    if (o.rfind("vehicle=", 0) == 0) apply_override(root, o, path);
  if (root.contains("vehicle") && root["vehicle"].is_string()) {
    std::string f = root["vehicle"].get<std::string>();
    if (fs::path(f).is_relative()) f = (fs::path(base_dir) / f).string();
    root["vehicle"] = files ? parse_json_text(*files->read(f), f) : parse_json_file(f);
    vehicle_file = f;
    vehicle_prefix = "";
  }
  for (const auto& o : overrides)
    if (o.rfind("vehicle=", 0) != 0) apply_override(root, o, path);
  if (vehicle_file != path && overrides_under(overrides, "vehicle"))
    vehicle_file += " (with --set vehicle.*)";
  return root;
}

// A file's fingerprint, read through `files`; a file that cannot be read is
// a case that fails, and fingerprints as such.
std::string content_hash(const std::string& file, const InputFiles& files) {
  try {
    return fingerprint_hex(*files.read(file));
  } catch (const InputError& e) {
    return std::string("unreadable: ") + e.what();
  }
}

}  // namespace

std::string fingerprint_hex(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bit
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

nlohmann::json expanded_scenario(const nlohmann::json& root, const std::string& path, const std::string& base_dir,
                                 const std::vector<std::string>& overrides, const InputFiles& files) {
  std::string vehicle_file, vehicle_prefix;
  nlohmann::json out = expand(root, path, base_dir, overrides, &files, vehicle_file, vehicle_prefix);
  // What the files the scenario names hold, so that a changed file is a changed case.
  nlohmann::json contents = nlohmann::json::object();
  auto add = [&](const nlohmann::json& name) {
    if (!name.is_string()) return;
    std::string f = name.get<std::string>();
    if (fs::path(f).is_relative()) f = (fs::path(base_dir) / f).string();
    contents[f] = content_hash(f, files);
  };
  if (out.contains("road") && out["road"].is_object() && out["road"].contains("file")) add(out["road"]["file"]);
  if (out.contains("trajectory_file")) add(out["trajectory_file"]);
  out["_file_contents"] = contents;
  return out;
}

Scenario scenario_from_json(nlohmann::json root_in, const std::string& path,
                            const std::string& base_dir, const std::vector<std::string>& overrides,
                            const std::atomic<int>* stop, ScenarioReuse* reuse, const InputFiles* files) {
  std::string vehicle_file, vehicle_prefix;
  nlohmann::json root = expand(std::move(root_in), path, base_dir, overrides, files, vehicle_file, vehicle_prefix);

  Scenario s;
  s.file = path;
  JsonObjectReader r(root, path, "");
  const nlohmann::json& vehicle = r.raw("vehicle");
  if (!vehicle.is_object()) r.fail("vehicle", "must be a file path or an object");
  s.vehicle = read_vehicle(vehicle, vehicle_file, vehicle_prefix);
  s.vehicle.wheel_inertia_scale = r.number_or("wheel_inertia_scale", Range::kPositive, 1.0);
  s.track_on_ground = r.boolean_or("track_on_ground", s.vehicle.track_ground_contact);
  s.wheel_compliance = r.boolean_or("wheel_compliance", s.vehicle.wheel_contact.has_value());
  if (s.wheel_compliance && !s.vehicle.wheel_contact)
    r.fail("wheel_compliance", "the vehicle gives no road_wheels.contact (its stiffness and damping)");
  // The calibration's inputs as text (%a: every bit of the scale); one that
  // failed is never kept, so a reused one stands.
  char scale[64];
  std::snprintf(scale, sizeof scale, "%a %d ", s.vehicle.wheel_inertia_scale, s.wheel_compliance ? 1 : 0);
  const std::string calibration_key = reuse ? scale + vehicle.dump() : "";
  if (reuse && reuse->calibration_key == calibration_key) {
    s.band_unstretched_length_m = reuse->band_unstretched_length_m;
    s.vehicle.track_pretension_N = reuse->pretension_N;
    s.vehicle.p_CI_C = reuse->idler_position_m;
  } else {
    const VehicleCalibration calibration = calibrate_vehicle(s.vehicle, s.wheel_compliance);
    if (!calibration.problem.empty())
      throw InputError(vehicle_file,
                       calibration.problem_key.empty() || vehicle_prefix.empty()
                           ? vehicle_prefix + calibration.problem_key
                           : vehicle_prefix + "." + calibration.problem_key,
                       "the vehicle cannot stand on flat ground: " + calibration.problem);
    s.band_unstretched_length_m = calibration.unstretched_band_length_m;
    s.vehicle.track_pretension_N = calibration.pretension_N;  // derived, where a tensioner's push is given
    s.vehicle.p_CI_C = calibration.idler_position_m;          // moved, where the band's length places it
    if (reuse) {
      reuse->calibration_key = calibration_key;
      reuse->band_unstretched_length_m = s.band_unstretched_length_m;
      reuse->pretension_N = s.vehicle.track_pretension_N;
      reuse->idler_position_m = s.vehicle.p_CI_C;
    }
  }
  const nlohmann::json& road = r.raw("road");
  s.road_json = road.dump();
  // A road read from a file is read again: the file may have changed.
  const bool reusable_road = reuse && road.is_object() && !road.contains("file");
  const std::string road_key = reusable_road ? base_dir + "\n" + s.road_json : "";
  if (reusable_road && reuse->road && reuse->road_key == road_key) {
    s.road = reuse->road;
  } else {
    s.road = read_road(road, path, base_dir, stop, files);
    if (reusable_road) {
      reuse->road_key = road_key;
      reuse->road = s.road;
    }
  }
  s.speed_kmh = r.number("speed_kmh", Range::kAny);  // negative: driving backwards
  if (!(std::abs(s.speed_kmh) <= 1000.0)) r.fail("speed_kmh", "must be within +-1000 km/h");
  s.duration_s = r.number("duration_s", Range::kPositive);
  if (!(s.duration_s <= 1e6)) r.fail("duration_s", "must be at most 1e6 s (11.6 days)");
  const std::string model = r.string_or("model", "reduced");
  if (model != "reduced" && model != "full")
    r.fail("model", "must be \"reduced\" or \"full\", got \"" + model + "\"");
  s.model = model == "full" ? ModelKind::kFull : ModelKind::kReduced;
  s.road_stiffness_N_per_m =
      r.number_or("road_stiffness_N_per_m", Range::kPositive, s.road_stiffness_N_per_m);
  s.road_damping_Ns_per_m =
      r.number_or("road_damping_Ns_per_m", Range::kNonNegative, s.road_damping_Ns_per_m);
  for (const char* key : {"road_stiffness_N_per_m", "road_damping_Ns_per_m"})
    if (s.wheel_compliance && r.has(key))
      r.fail(key, "the compliant wheels press into the road with the vehicle's road_wheels.contact; set "
                  "wheel_compliance to false for this one");
  // Penalty contact is stiff: the traditional model defaults to BDF. Without
  // SUNDIALS (the browser) to dopri, which on Fig 4 is as quick (0.26 s
  // against 0.30 s: 3414 steps of 10 evaluations against 10039 of 2).
  if (s.model == ModelKind::kFull)
    s.solver.method = solver_method_available(SolverMethod::kBdf) ? SolverMethod::kBdf : SolverMethod::kDopri;
  s.output_interval_s = r.number_or("output_interval_s", Range::kPositive, s.output_interval_s);
  if (s.output_interval_s > s.duration_s) r.fail("output_interval_s", "must not exceed duration_s");
  if (s.duration_s / s.output_interval_s > 1e8)
    r.fail("output_interval_s", "gives more than 1e8 output samples over duration_s");
  s.start_x_m = r.number_or("start_x_m", Range::kAny, s.start_x_m);
  s.amplitude_after_s = r.number_or("amplitude_after_s", Range::kNonNegative,
                                    std::min(s.amplitude_after_s, 0.5 * s.duration_s));
  if (s.amplitude_after_s >= s.duration_s)
    r.fail("amplitude_after_s", "must be shorter than duration_s");
  s.trajectory_step_m = r.number_or("trajectory_step_m", Range::kPositive, s.trajectory_step_m);
  if (r.has("trajectory_file")) {
    s.trajectory_file = r.string("trajectory_file");
    if (fs::path(s.trajectory_file).is_relative())
      s.trajectory_file = (fs::path(base_dir) / s.trajectory_file).string();
    // Read now, once: the run parses these bytes.
    try {
      s.trajectory_file_bytes = files ? files->read(s.trajectory_file) : InputFiles().read(s.trajectory_file);
    } catch (const InputError& e) {
      r.fail("trajectory_file", e.what());
    }
  }
  if (r.has("reduced")) {
    auto reduced = r.object("reduced");
    s.wheel_inertia_on_road = reduced.boolean_or("wheel_inertia", s.wheel_inertia_on_road);
    reduced.finish();
  }
  // The wheel inertia on the road feels the trajectory's curvature: its
  // default trajectory is the C2 quintic; the paper's model keeps the
  // paper's C1 cubic (MODEL.md s4; Scenario::trajectory_fit).
  if (r.has("trajectory_fit")) {
    const std::string fit = r.string("trajectory_fit");
    if (fit != "cubic" && fit != "quintic")
      r.fail("trajectory_fit", "must be \"cubic\" or \"quintic\", got \"" + fit.substr(0, 16) + "\"");
    s.trajectory_fit_key = fit == "quintic" ? TrajectoryFit::kQuintic : TrajectoryFit::kCubic;
  }
  if (const auto smooth = s.road->smoothness();
      smooth && !r.has("trajectory_step_m") && s.trajectory_fit() == TrajectoryFit::kQuintic &&
      smooth->max_curvature_per_m * s.vehicle.wheel_radius_m <= 0.5)
    s.trajectory_step_m = std::clamp(smooth->length_m / 20.0, s.trajectory_step_m, kSmoothTrajectoryStep_m);
  if (r.has("sweep")) r.raw("sweep");  // read by `trackride sweep` (sweep.hpp); a run takes the base values
  if (r.has("solver")) {
    auto sol = r.object("solver");
    if (sol.has("method")) {
      const std::optional<SolverMethod> method = solver_method_named(sol.string("method"));
      if (!method) sol.fail("method", "must be \"auto\", \"dopri\", \"ark4\", \"ark5\", \"adams\", \"bdf\" or \"erk\"");
      if (!solver_method_available(*method))
        sol.fail("method", "\"" + sol.string("method") +
                               "\" needs SUNDIALS, which this build (the browser's) does not have: use \"auto\", \"dopri\", \"ark4\" or \"ark5\"");
      s.solver.method = *method;
    }
    s.solver.rtol = sol.number_or("rtol", Range::kPositive, s.solver.rtol);
    s.solver.atol = sol.number_or("atol", Range::kPositive, s.solver.atol);
    s.solver.max_step_s = sol.number_or("max_step_s", Range::kPositive, s.solver.max_step_s);
    const double steps = sol.number_or("max_steps", Range::kPositive, s.solver.max_steps);
    if (!(steps >= 1 && steps <= 1e12)) sol.fail("max_steps", "must be from 1 to 1e12");
    s.solver.max_steps = static_cast<long>(steps);
    const double max_order = sol.number_or("max_order", Range::kNonNegative, 0);
    const int order_cap = s.solver.method == SolverMethod::kBdf ? 5 : 12;
    if (max_order != std::floor(max_order) || max_order > order_cap)
      sol.fail("max_order", "must be a whole number from 0 (the method's default) to " + std::to_string(order_cap) +
                                " for " + solver_method_name(s.solver.method));
    s.solver.max_order = static_cast<int>(max_order);
    s.solver.max_wall_s = sol.number_or("max_wall_s", Range::kNonNegative, 0.0);
    s.solver.airborne_rate_tolerance_scale =
        sol.number_or("airborne_rate_tolerance_scale", Range::kPositive, s.solver.airborne_rate_tolerance_scale);
    if (s.solver.airborne_rate_tolerance_scale < 1.0)
      sol.fail("airborne_rate_tolerance_scale", "must be >= 1 (it loosens, never tightens)");
    sol.finish();
  }
  r.finish();
  return s;
}

}  // namespace trackride

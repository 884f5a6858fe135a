// Scenario files: what to simulate (vehicle, road, speed, duration, solver),
// read and validated once, with command-line overrides by dotted path.
#pragma once

#include <atomic>
#include <map>
#include <mutex>
#include <istream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "trackride/integrator.hpp"
#include "trackride/road.hpp"
#include "trackride/trajectory.hpp"
#include "trackride/vehicle.hpp"

namespace trackride {

enum class ModelKind {
  kReduced,  ///< "reduced": the paper's reduced model (wheels on the trajectory)
  kFull,     ///< "full": the traditional penalty-contact model (docs/MODEL.md s17)
};
/// The name scenario files use ("reduced", "full").
const char* model_name(ModelKind model);

/// The default trajectory step on smooth roads (Scenario::trajectory_step_m), m.
constexpr double kSmoothTrajectoryStep_m = 0.01;

struct Scenario {
  std::string file;              ///< the scenario file, for messages
  VehicleParams vehicle;
  /// S_0 of eq 13 for `vehicle`, m (calibration.hpp), computed once at load;
  /// recalibrate if the vehicle is changed afterwards (wheel inertia aside:
  /// the static solve does not see it).
  double band_unstretched_length_m = 0;
  std::shared_ptr<const Road> road;
  std::string road_json;         ///< the road object as given, JSON text (for the summary)
  double speed_kmh = 0;          ///< forward > 0, backwards < 0
  double duration_s = 0;         ///< > 0
  double output_interval_s = 0.01;
  double start_x_m = 0;          ///< chassis centre of mass at t = 0
  double amplitude_after_s = 2;  ///< start-up window excluded from the amplitudes
                                 ///< (default min(2 s, duration / 2))
  /// The trajectory's grid, m: as given, else 1 mm, or on an analytic road
  /// with the quintic fit (Road::smoothness: flat, sine and pit roads whose
  /// curvature stays below half the wheel's, so that no wheel bridges a dip)
  /// the road's length scale / 20, at most kSmoothTrajectoryStep_m and at
  /// least 1 mm, where the quintic's error between exact nodes, O(h^6), is
  /// below about 2.2e-11 of the road's height (docs/MODEL.md s4).
  double trajectory_step_m = 0.001;
  std::string trajectory_file;   ///< optional precomputed trajectory (trackride trajectory)
  /// Its bytes, read when the scenario is (through the reader's InputFiles,
  /// where it has them): the run parses these, not the file again.
  std::shared_ptr<const std::string> trajectory_file_bytes;
  ModelKind model = ModelKind::kReduced;
  /// reduced.wheel_inertia: the reduced model keeps J_w of the wheels on the
  /// road (Model::set_wheel_inertia_on_road; docs/MODEL.md s7b). On by
  /// default: it agrees with the full model at k = 1e9 N/m within 2 % where
  /// the paper's J_w = 0 (false) is up to 10 % off.
  bool wheel_inertia_on_road = true;
  /// trajectory_fit, if the scenario gives it (else trajectory_fit() follows
  /// the model).
  std::optional<TrajectoryFit> trajectory_fit_key;
  /// How the trajectory is held between its nodes: as given, else the C2
  /// quintic with the wheel inertia on the road and the paper's C1 cubic
  /// without it (and for the traditional model, which uses it only to start).
  TrajectoryFit trajectory_fit() const {
    if (trajectory_fit_key) return *trajectory_fit_key;
    return wheel_inertia_on_road && model == ModelKind::kReduced ? TrajectoryFit::kQuintic : TrajectoryFit::kCubic;
  }
  /// full model with rigid wheels: the penalty k, c of eq 8 that stands in
  /// for rigid ground (a vehicle's road_wheels.contact replaces them where
  /// wheel_compliance is on).
  double road_stiffness_N_per_m = 1e7;  ///< > 0
  double road_damping_Ns_per_m = 5e4;   ///< >= 0
  /// track_on_ground: the band's lower run rests on the ground (docs/MODEL.md
  /// s8b); default the vehicle's track.ground_contact.
  bool track_on_ground = false;
  /// wheel_compliance: the vehicle's road_wheels.contact under the wheels, in
  /// either model (s8c); default on where the vehicle gives it. Off: rigid.
  bool wheel_compliance = false;
  SolverOptions solver;

  double speed_mps() const { return speed_kmh / 3.6; }
};

/// The files scenarios name (a vehicle file, a road's profile, a trajectory
/// file), each read once: a later read of the same path gets the bytes of
/// the first, so that what a sweep fingerprints is what its cases run,
/// whatever happens to the file meanwhile (docs/RELIABILITY.md, fourth
/// pass). Thread-safe; a file that cannot be read is refused each time.
class InputFiles {
 public:
  /// The bytes of the file at `path`. Throws InputError naming it: "not a
  /// regular file" (a device or a pipe could be read forever) or "cannot
  /// open file"; `kind` ("profile file") joins the message as it names it.
  std::shared_ptr<const std::string> read(const std::string& path, const std::string& kind = "") const;

 private:
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::shared_ptr<const std::string>> files_;
};

/// Reads `path`, applies `overrides` ("dotted.key=value", value parsed as
/// JSON, else taken as a string) and validates everything. Throws InputError,
/// or Interrupted once *stop is set (a long random road is generated as the
/// scenario is read).
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides,
                       const std::atomic<int>* stop = nullptr);

/// What a reader of several scenarios may take from the one it read before
/// instead of making it again, where it would be made from the same input:
/// the road, from the same road object (and base directory; never a road
/// read from a file, which may have changed), and the vehicle's calibration,
/// from the same vehicle object, wheel_inertia_scale and wheel_compliance.
/// Both are deterministic, so a scenario read with it is the one read
/// without, bit for bit. A mobility search's runs of one course differ only
/// in speed, duration and window, and so share both (docs/PERFORMANCE.md,
/// issue 26). Holds the last one of each; one per thread.
struct ScenarioReuse {
  std::string road_key, calibration_key;
  std::shared_ptr<const Road> road;
  double band_unstretched_length_m = 0, pretension_N = 0;
  Vec2 idler_position_m{0, 0};
};

/// The same from JSON text (a scenario file's contents); `path` names it in
/// messages and relative paths (vehicle, profile, trajectory files) are
/// resolved against `base_dir`. With `reuse`, the road and the calibration
/// are taken from it where it holds them for this input, and left in it.
Scenario scenario_from_text(const std::string& json_text, const std::string& path,
                            const std::string& base_dir, const std::vector<std::string>& overrides,
                            const std::atomic<int>* stop = nullptr, ScenarioReuse* reuse = nullptr,
                            const InputFiles* files = nullptr);

/// Reads a profile CSV with header `x_m,y_m`. Throws InputError naming the line.
void read_profile_csv(const std::string& path, std::vector<double>& x_m, std::vector<double>& y_m);
/// The same from a stream; `path` names it in messages.
void read_profile_csv(std::istream& in, const std::string& path, std::vector<double>& x_m,
                      std::vector<double>& y_m);

}  // namespace trackride

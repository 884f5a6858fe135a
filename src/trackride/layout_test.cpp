// Vehicle layouts beyond Table 1: the M113 (front drive, five stations, heavy
// arms, track mass, preloaded bars), reverse driving, and arm stops.
#include <gtest/gtest.h>

#include <cstdio>

#include <algorithm>
#include <cmath>

#include "trackride/equilibrium.hpp"
#include "trackride/json_input.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"

namespace trackride {
namespace {

const std::string kSource = TRACKRIDE_SOURCE_DIR;

Scenario on(const std::string& vehicle, nlohmann::json road, double speed_kmh, double duration_s,
            std::vector<std::string> overrides = {}) {
  nlohmann::json j = {{"vehicle", "vehicles/" + vehicle}, {"road", road}, {"speed_kmh", speed_kmh},
                      {"duration_s", duration_s}, {"amplitude_after_s", 0.0}};
  return scenario_from_json(j, "test scenario", kSource, overrides);
}

struct Static {
  std::unique_ptr<Model> model;
  InitialState start;
  Evaluation ev;
};

Static stand(const Scenario& s, double vx_mps = 0.0) {
  Static st{make_model(s, make_trajectory(s)), {}, {}};
  st.start = static_equilibrium(*st.model, s.start_x_m, vx_mps);
  st.ev = st.model->make_evaluation();
  EXPECT_TRUE(st.model->evaluate(st.start.y.data(), st.start.modes, st.ev));
  return st;
}

TEST(Layout, M113CarriesItsWeightOnTheLoadsItsGeometryImplies) {
  const Scenario s = on("m113.json", {{"type", "flat"}}, 0, 1);
  const VehicleParams& v = s.vehicle;
  ASSERT_TRUE(v.sprocket_at_front);
  // M113.md s3: 11342.86 kg with the arms (5 x 150.52) and the track (2288.54).
  EXPECT_NEAR(v.total_mass_kg(), 11342.86, 1e-9);
  // Preload 2e4 N m at the as-built 0.43549 rad on 5e4 N m/rad: free at 0.83549 rad.
  EXPECT_NEAR(v.suspension.arm_free_angle_rad, 0.83549, 1e-12);
  const Static st = stand(s);
  const double weight = v.total_mass_kg() * v.gravity_mps2;
  double loads = 0, moment_C = 0;
  const Vec2 c{st.start.y[0], st.start.y[1]};
  for (const WheelState& w : st.ev.wheels) {
    loads += w.road_force.y();
    moment_C += cross(w.p_G - c, w.road_force);
  }
  EXPECT_NEAR(loads, weight, 1e-6 * weight);  // vertical balance
  // Moment balance about C: the road forces against the weights of the parts
  // hung off the chassis (sprocket, idler, wheels, arms at mid-arm).
  const Rotation R(st.start.y[2]);
  double weights = cross(R * v.p_CS_C, {0, -v.sprocket_mass_kg * v.gravity_mps2}) +
                   cross(R * v.p_CI_C, {0, -v.idler_mass_kg * v.gravity_mps2});
  for (const WheelState& w : st.ev.wheels)
    weights += cross(w.p_W - c, {0, -v.wheel_mass_kg * v.gravity_mps2}) +
               cross(0.5 * (w.p_B + w.p_W) - c, {0, -v.arm_mass_kg * v.gravity_mps2});
  EXPECT_NEAR(moment_C + weights, 0.0, 1e-6 * weight);
  // Each bar carries its wheel: k (alpha_0 - alpha) = the road's and the
  // band's moments about the pivot, less the wheel's and arm's weight.
  for (const WheelState& w : st.ev.wheels) {
    const double bar = v.suspension.torsion_stiffness_Nm_per_rad * (v.suspension.arm_free_angle_rad - w.alpha_rad);
    const double weight_moment = -(w.p_W - w.p_B).x() * (v.wheel_mass_kg + 0.5 * v.arm_mass_kg) * v.gravity_mps2;
    EXPECT_NEAR(bar + weight_moment + w.road_moment_B_Nm + w.moment_tension_Nm, 0.0, 1e-6 * weight);
    EXPECT_GT(w.alpha_rad, 0.0);
    EXPECT_LT(w.alpha_rad, v.suspension.arm_free_angle_rad);
  }
  // At rest the band has its pretension in every span.
  for (double t : st.ev.tension_N) EXPECT_NEAR(t, v.track_pretension_N, 1e-6 * v.track_pretension_N);
}

std::vector<std::string> m113_settling() {
  return {"vehicle.idler.friction_moment_Nm=20", "vehicle.damping.vertical_Ns_per_m=5000",
          "vehicle.damping.pitch_Nms_per_rad=30000"};
}

// Steady driving on a flat road: the drive's power goes into band slip and
// the idler, the torque is (traction + idler loss) R_spr with its sign.
void expect_power_balance(const Scenario& s) {
  const Static st = stand(s, s.speed_mps());
  SolverOptions tight;
  tight.rtol = 1e-10;
  tight.atol = 1e-12;
  const RunResult r = simulate(*st.model, st.start, s.duration_s, 0.5, tight);
  Evaluation ev = st.model->make_evaluation();
  const Sample& end = r.samples.back();
  ASSERT_TRUE(st.model->evaluate(end.y.data(), end.modes, ev));
  ASSERT_NEAR(ev.chassis_acc.x(), 0.0, 1e-7);
  EXPECT_GT(ev.sprocket_power_W, 0.0);  // the drive feeds the vehicle, either way round
  EXPECT_NEAR(ev.sprocket_power_W, ev.dissipated_W, 1e-6 * ev.sprocket_power_W);
  double traction = 0;
  for (const WheelState& w : ev.wheels) traction += w.friction_N;
  const double direction = s.speed_kmh > 0 ? 1.0 : -1.0;
  EXPECT_NEAR(traction, s.vehicle.damping_x_Ns_per_m * end.y[3], 1e-6 * std::abs(traction));
  const double idler = direction * s.vehicle.idler_friction_moment_Nm / s.vehicle.idler_radius_m;
  EXPECT_NEAR(ev.sprocket_torque_Nm, (traction + idler) * s.vehicle.sprocket_radius_m, 1e-8);
  EXPECT_EQ(std::signbit(ev.sprocket_torque_Nm), direction < 0);
  EXPECT_NEAR(end.y[3], s.speed_mps(), 0.01 * std::abs(s.speed_mps()));
}

TEST(Layout, FrontDriveBalancesPowerAndPullsTheTopRun) {
  // The M113 has no body damping (Chrono has none) and a lightly damped pitch
  // mode (about 5 s to decay): with Table 1's body damping it settles within 30 s.
  const Scenario s = on("m113.json", {{"type", "flat"}}, 30, 30, m113_settling());
  expect_power_balance(s);
  const Static st = stand(s, s.speed_mps());
  SolverOptions o;
  const RunResult r = simulate(*st.model, st.start, 3.0, 0.5, o);
  Evaluation ev = st.model->make_evaluation();
  ASSERT_TRUE(st.model->evaluate(r.samples.back().y.data(), r.samples.back().modes, ev));
  // Front drive: the sprocket pulls the top run, the tightest span.
  const auto top = ev.tension_N.back();
  for (std::size_t j = 0; j + 1 < ev.tension_N.size(); ++j) EXPECT_LT(ev.tension_N[j], top);
}

TEST(Layout, ReversingBalancesPowerWithTheSprocketTurningTheOtherWay) {
  expect_power_balance(on("paper.json", {{"type", "flat"}}, -30, 6));
  expect_power_balance(on("m113.json", {{"type", "flat"}}, -30, 30, m113_settling()));
}

TEST(Layout, ReversingAcrossThePitGetsOver) {
  // The paper's pit, 10 m behind the start, crossed backwards at 30 km/h.
  const RunArtifacts run = run_scenario(on("paper.json", {{"type", "pit"}, {"depth_m", 2.0}, {"sigma2_m2", 0.5},
                                                          {"center_m", -10.0}}, -30, 3.5));
  ASSERT_TRUE(run.failure.empty()) << run.failure;
  EXPECT_LT(run.rows.back()[1], -10.0 - 6.0);  // all of it past the pit
  EXPECT_GT(run.summary.contact_switches, 12);  // every wheel flew and landed
  EXPECT_GT(run.summary.vertical_amplitude_m, 0.1);
}

// The index of timeseries column `name`.
std::size_t column(const RunArtifacts& run, const std::string& name) {
  const auto at = std::find(run.columns.begin(), run.columns.end(), name);
  EXPECT_NE(at, run.columns.end()) << name;
  return static_cast<std::size_t>(at - run.columns.begin());
}

double min_arm_angle(const RunArtifacts& run) {
  double lo = 1e9;
  for (int i = 1; i <= 6; ++i) {
    const std::size_t alpha = column(run, "alpha" + std::to_string(i) + "_rad");
    for (const auto& row : run.rows) lo = std::min(lo, row[alpha]);
  }
  return lo;
}

TEST(Layout, BumpStopsEngageOnThePit) {
  // At 10 km/h wheel 6 lands on the far edge of the pit hard enough to swing
  // its arm up to horizontal. A bump stop at 0.3 rad engages and, the stiffer
  // it is, holds the arm closer to 0.3 rad, at the price of a harder hit. (In
  // contact the arm angle is set by the road and the chassis, so a stop acts
  // through the load it adds.)
  const nlohmann::json pit = {{"type", "pit"}, {"depth_m", 2.0}, {"sigma2_m2", 0.5}, {"center_m", 10.0}};
  auto with_stop = [&](const char* k) {
    return run_scenario(on("paper.json", pit, 10, 9,
                           {std::string("vehicle.road_wheels.bump_stop={\"angle_rad\":0.3,\"stiffness_Nm_per_rad\":") + k + "}"}));
  };
  const RunArtifacts free_arms = run_scenario(on("paper.json", pit, 10, 9));
  const RunArtifacts soft = with_stop("1e6"), stiff = with_stop("1e7");
  ASSERT_TRUE(free_arms.failure.empty() && soft.failure.empty() && stiff.failure.empty());
  EXPECT_LT(min_arm_angle(free_arms), 0.01);
  EXPECT_LT(min_arm_angle(soft), 0.3);  // engaged
  EXPECT_GT(min_arm_angle(soft), min_arm_angle(free_arms) + 0.1);
  EXPECT_GT(min_arm_angle(stiff), min_arm_angle(soft) + 0.05);
  EXPECT_GT(min_arm_angle(stiff), 0.3 - 0.1);
  EXPECT_GT(stiff.summary.max_normal_force_N, soft.summary.max_normal_force_N);
}

// Table 1's vehicle with every x negated: the sprocket at the front, the
// pivots in the opposite order, every trailing arm leading.
nlohmann::json mirrored_paper_vehicle() {
  nlohmann::json v = parse_json_file(kSource + "/vehicles/paper.json");
  auto flip = [](nlohmann::json& p) { p[0] = -p[0].get<double>(); };
  flip(v["sprocket"]["position_m"]);
  flip(v["idler"]["position_m"]);
  nlohmann::json& pivots = v["road_wheels"]["pivot_positions_m"];
  for (auto& p : pivots) flip(p);
  std::reverse(pivots.begin(), pivots.end());
  v["road_wheels"]["arms"] = "leading";
  return v;
}

// The pit at 30 km/h as a measured profile (1 cm samples), and its mirror
// image x -> -x, driven backwards by the mirrored vehicle. The trajectories
// are built on 0.1 mm grids: with a slack span the band's tension is the
// friction behind it, which moves by some 4.5 N per micrometre per second of
// slip, and the two grids' different node positions must not show through.
// Both models: the default (the wheel inertia on the road, the quintic
// trajectory) on the profile's C2 spline, and the paper's (no inertia, the
// cubic) on its C1 fit. (The default on the C1 fit differs by 17.5 N in a
// span: the road's own curvature jumps at every sample, and the inertia feels
// them where each grid's node interval puts them; with the cubic trajectory it
// was 26 N.)
TEST(Layout, AMirroredVehicleDrivenTheOtherWayGivesTheMirroredHistory) {
  std::vector<double> x, y, mx, my;
  for (int k = 0; k <= 2000; ++k) {
    x.push_back(-5.0 + 0.01 * k);
    y.push_back(-2.0 * std::exp(-(x.back() - 10.0) * (x.back() - 10.0) / 0.5));
  }
  for (int k = 2000; k >= 0; --k) {
    mx.push_back(-x[k]);
    my.push_back(y[k]);
  }
  // dopri, and ark4, whose outputs come from its quintic extension over steps
  // three times longer (with the cubic one its tensions differed by 1.6 N).
  for (const char* method : {"dopri", "ark4"})
  for (const bool inertia : {true, false}) {
    SCOPED_TRACE(std::string(method) + (inertia ? ", wheel inertia on the road, C2 spline" : ", the paper's model, C1 cubic"));
    auto run = [inertia, method](nlohmann::json vehicle, const std::vector<double>& rx, const std::vector<double>& ry,
                                 double speed) {
      const nlohmann::json road = {{"type", "profile"}, {"x_m", rx}, {"y_m", ry},
                                   {"interpolation", inertia ? "spline" : "cubic"}};
      nlohmann::json j = {{"vehicle", vehicle}, {"road", road}, {"speed_kmh", speed}, {"duration_s", 3.5},
                          {"amplitude_after_s", 0.0}, {"trajectory_step_m", 0.0001},
                          {"reduced", {{"wheel_inertia", inertia}}},
                          {"solver", {{"method", method}, {"rtol", 1e-9}, {"atol", 1e-11}}}};
      return run_scenario(scenario_from_json(j, "mirror", kSource, {}));
    };
    const RunArtifacts a = run(parse_json_file(kSource + "/vehicles/paper.json"), x, y, 30);
    const RunArtifacts b = run(mirrored_paper_vehicle(), mx, my, -30);
    ASSERT_TRUE(a.failure.empty() && b.failure.empty()) << a.failure << b.failure;
    ASSERT_TRUE(b.model->vehicle().sprocket_at_front);
    ASSERT_EQ(a.rows.size(), b.rows.size());
    const int n = 6;
    EXPECT_GT(a.summary.contact_switches, 30);  // the crossing is full of lift-offs
    EXPECT_EQ(a.summary.contact_switches, b.summary.contact_switches);
    double worst_y = 0, worst_x = 0, worst_pitch = 0, worst_alpha = 0, worst_tension = 0;
    for (std::size_t k = 0; k < a.rows.size(); ++k) {
      const auto &ra = a.rows[k], &rb = b.rows[k];
      worst_x = std::max(worst_x, std::abs(ra[1] + rb[1]));
      worst_y = std::max(worst_y, std::abs(ra[2] - rb[2]));
      worst_pitch = std::max(worst_pitch, std::abs(ra[3] + rb[3]));
      for (int i = 1; i <= n; ++i)  // wheel i is the mirror's wheel n + 1 - i
        worst_alpha = std::max(worst_alpha, std::abs(ra[column(a, "alpha" + std::to_string(i) + "_rad")] -
                                                     rb[column(b, "alpha" + std::to_string(n + 1 - i) + "_rad")]));
      auto tension = [](const RunArtifacts& run, int span) { return column(run, "tension" + std::to_string(span) + "_N"); };
      for (int j = 1; j <= n + 1; ++j)  // span j (rear circle to wheel j ...) is the mirror's span n + 2 - j
        worst_tension = std::max(worst_tension, std::abs(ra[tension(a, j)] - rb[tension(b, n + 2 - j)]));
      worst_tension = std::max(worst_tension, std::abs(ra[tension(a, n + 2)] - rb[tension(b, n + 2)]));  // top run
    }
    EXPECT_LT(worst_x, 1e-6);
    EXPECT_LT(worst_y, 1e-6);
    EXPECT_LT(worst_pitch, 1e-6);
    EXPECT_LT(worst_alpha, 1e-5);
    EXPECT_LT(worst_tension, 1.0);  // N, on 10 kN
    std::printf("mirror %s, %s: x %.3g m, y %.3g m, pitch %.3g rad, alpha %.3g rad, tension %.3g N\n", method,
                inertia ? "inertia, spline" : "paper, cubic", worst_x, worst_y, worst_pitch, worst_alpha, worst_tension);
  }
}

TEST(Layout, ATensionerSpringIsABandStiffnessInSeries) {
  // K = S k_t / 4 in series with K_es; S is the loop at full droop.
  const double k_es = on("paper.json", {{"type", "flat"}}, 0, 1).vehicle.track_axial_stiffness_N;
  const Scenario both = on("paper.json", {{"type", "flat"}}, 0, 1,
                           {"vehicle.track.tensioner={\"stiffness_N_per_m\":1e6}"});
  const Scenario alone = on("paper.json", {{"type", "flat"}}, 0, 1,
                            {"vehicle.track.tensioner={\"stiffness_N_per_m\":1e6}", "vehicle.track.axial_stiffness_N=null"});
  const double k_t = alone.vehicle.track_axial_stiffness_N;
  // Table 1's loop lies between twice the sprocket-idler distance (11.4 m) and
  // the perimeter of the box round all its circles (14.5 m).
  EXPECT_GT(k_t, 1e6 * 11.4 / 4.0);
  EXPECT_LT(k_t, 1e6 * 14.5 / 4.0);
  EXPECT_NEAR(1.0 / both.vehicle.track_axial_stiffness_N, 1.0 / k_es + 1.0 / k_t, 1e-15);
}

TEST(Layout, ImpossibleLayoutsAreRefusedNamingTheKey) {
  auto error = [](std::vector<std::string> o) {
    try {
      on("paper.json", {{"type", "flat"}}, 0, 1, std::move(o));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string v = kSource + "/vehicles/paper.json (with --set vehicle.*): ";
  EXPECT_EQ(error({"vehicle.sprocket.position_m=[0,-0.77]"}),
            v + "sprocket.position_m: the sprocket must be behind the rearmost pivot or ahead of the frontmost");
  EXPECT_EQ(error({"vehicle.sprocket.position_m=[3.0,-0.31]"}),
            v + "idler.position_m: the idler must be at the other end from the sprocket: behind the rearmost pivot");
  EXPECT_EQ(error({"vehicle.road_wheels.bump_stop={\"angle_rad\":0.5,\"stiffness_Nm_per_rad\":1e6}",
                   "vehicle.road_wheels.rebound_stop={\"angle_rad\":0.4,\"stiffness_Nm_per_rad\":1e6}"}),
            v + "road_wheels.rebound_stop: angle_rad must exceed bump_stop.angle_rad (no travel left between the stops)");
  EXPECT_EQ(error({"vehicle.track.tensioner={\"stiffness_N_per_m\":1e5,\"travel_m\":0.1}"}),
            v + "track.tensioner: no travel left: the pretension compresses it by 0.200000 m of its 0.100000 m travel");
  EXPECT_EQ(error({"vehicle.road_wheels.torsion_preload={\"moment_Nm\":1e4,\"at_angle_rad\":0.5}"}),
            v + "road_wheels.torsion_preload: give either arm_free_angle_rad or torsion_preload, not both");
}

}  // namespace
}  // namespace trackride

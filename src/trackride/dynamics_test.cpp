// Physics of the assembled reduced model: statics, power balance, the known
// limits, and the switching rules on the paper's pit.
#include "trackride/dynamics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>

#include "trackride/equilibrium.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"

namespace trackride {
namespace {

const std::string kSource = TRACKRIDE_SOURCE_DIR;

Scenario scenario(nlohmann::json road, double speed_kmh, double duration_s,
                  std::vector<std::string> overrides = {}, const std::string& vehicle = "vehicles/paper.json") {
  nlohmann::json j = {{"vehicle", vehicle}, {"road", road},
                      {"speed_kmh", speed_kmh}, {"duration_s", duration_s},
                      {"amplitude_after_s", 0.0}};
  return scenario_from_json(j, "test scenario", kSource, overrides);
}

struct Built {
  std::shared_ptr<const Trajectory> trajectory;
  std::unique_ptr<Model> model;
};

Built build(const Scenario& s) {
  Built b;
  b.trajectory = make_trajectory(s);
  b.model = make_model(s, b.trajectory);
  return b;
}

// Eq 9's tanh: within 3e-16 of std::tanh everywhere (tiny, moderate and
// saturated slips, both signs), odd, and exactly +-1 where the friction is
// saturated.
TEST(Dynamics, FrictionTanhIsTanh) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> exponent(-12.0, 1.5);
  double worst = 0.0;
  for (int k = 0; k < 200000; ++k) {
    const double x = (k % 2 ? -1.0 : 1.0) * std::pow(10.0, exponent(rng));
    worst = std::max(worst, std::abs(friction_tanh(x) - std::tanh(x)));
    ASSERT_EQ(friction_tanh(-x), -friction_tanh(x)) << x;
  }
  EXPECT_LE(worst, 3e-16);
  EXPECT_GT(worst, 0.0);  // not std::tanh itself
  EXPECT_EQ(friction_tanh(0.0), 0.0);
  EXPECT_EQ(friction_tanh(25.0), 1.0);
  EXPECT_EQ(friction_tanh(-1e6), -1.0);
}

TEST(Dynamics, StaticEquilibriumOnFlatRoad) {
  const Scenario s = scenario({{"type", "flat"}}, 0.0, 1.0);
  const Built b = build(s);
  const InitialState start = static_equilibrium(*b.model, 0.0, 0.0);
  Evaluation ev = b.model->make_evaluation();
  ASSERT_TRUE(b.model->evaluate(start.y.data(), start.modes, ev));
  double loads = 0;
  for (const WheelState& w : ev.wheels) {
    EXPECT_GT(w.load_N, 0.0);
    loads += w.load_N;
  }
  const double weight = s.vehicle.total_mass_kg() * s.vehicle.gravity_mps2;
  EXPECT_NEAR(loads, weight, 1e-6 * weight);  // eq 1 at rest: sum F_N = m g
  EXPECT_NEAR(ev.pitch_acc, 0.0, 1e-9);
  // docs/PAPER.md: the band rising to the sprocket unloads wheel 1.
  for (int i = 1; i < 6; ++i) EXPECT_LT(ev.wheels[0].load_N, ev.wheels[i].load_N);
  // At rest the band carries its pretension everywhere, and no drive torque.
  for (double t : ev.tension_N) EXPECT_NEAR(t, s.vehicle.track_pretension_N, 1e-6);
  EXPECT_NEAR(ev.sprocket_torque_Nm, 0.0, 1e-6);
  // Static wheel travel: the paper's suspension is stiff (docs/PAPER.md: ~2 cm).
  const double travel = s.vehicle.arm_length_m *
                        (std::sin(s.vehicle.suspension.arm_free_angle_rad) - std::sin(ev.wheels[3].alpha_rad));
  EXPECT_GT(travel, 0.005);
  EXPECT_LT(travel, 0.04);
  // Nothing moves over a second.
  const RunResult r = simulate(*b.model, start, 1.0, 0.1, SolverOptions{});
  for (const Sample& smp : r.samples) {
    EXPECT_NEAR(smp.y[1], start.y[1], 1e-9);
    EXPECT_NEAR(smp.y[2], start.y[2], 1e-9);
    EXPECT_NEAR(smp.y[0], 0.0, 1e-9);
  }
  EXPECT_EQ(r.stats.contact_switches, 0);
}

struct ChassisModes {
  std::vector<double> hz;     ///< oscillatory modes, ascending
  double fastest = 0;         ///< most negative real eigenvalue, 1/s
  double added_mass_kg = 0;   ///< sum over wheels on the road of J_w / (l cos theta)^2
  double total_mass_kg = 0;
  double bars_stiffness_N_per_m = 0;  ///< sum over wheels of k_tb / (l cos theta)^2, the bars alone
};

// Finite-difference Jacobian of the chassis states about the flat-road
// equilibrium at 30 km/h (x is cyclic), and its eigenvalues.
ChassisModes linearised_chassis_modes(bool wheel_inertia) {
  const Scenario s = scenario({{"type", "flat"}}, 30.0, 1.0,
                              {std::string("reduced.wheel_inertia=") + (wheel_inertia ? "true" : "false")});
  const Built b = build(s);
  const InitialState start = static_equilibrium(*b.model, 0.0, s.speed_mps());
  Evaluation ev = b.model->make_evaluation();
  auto accel = [&](std::vector<double> y) {
    std::vector<double> d(y.size());
    EXPECT_TRUE(b.model->evaluate(y.data(), start.modes, ev));
    b.model->derivatives(y.data(), start.modes, ev, d.data());
    return d;
  };
  const int states[] = {1, 2, 3, 4, 5};  // y, psi, vx, vy, psi_dot
  Eigen::MatrixXd jac(5, 5);
  const std::vector<double> f0 = accel(start.y);
  for (int c = 0; c < 5; ++c) {
    std::vector<double> y = start.y;
    y[states[c]] += 1e-7;
    const std::vector<double> f1 = accel(y);
    for (int r = 0; r < 5; ++r) jac(r, c) = (f1[states[r]] - f0[states[r]]) / 1e-7;
  }
  ChassisModes m;
  const Eigen::EigenSolver<Eigen::MatrixXd> eigen(jac);
  for (const auto& l : eigen.eigenvalues()) {
    EXPECT_LT(l.real(), 0.0);  // stable
    if (l.imag() > 0) m.hz.push_back(std::abs(l) / (2 * M_PI));
    if (l.imag() == 0) m.fastest = std::min(m.fastest, l.real());
  }
  std::sort(m.hz.begin(), m.hz.end());
  accel(start.y);
  const VehicleParams& v = s.vehicle;
  for (const WheelState& w : ev.wheels) {
    const double lever = v.arm_length_m * std::cos(w.theta_rad);
    m.added_mass_kg += v.arm_inertia_kgm2() / (lever * lever);
  }
  m.total_mass_kg = v.total_mass_kg();
  for (const WheelState& w : ev.wheels) {
    const double lever = v.arm_length_m * std::cos(w.theta_rad);
    m.bars_stiffness_N_per_m += v.suspension.torsion_stiffness_Nm_per_rad / (lever * lever);
  }
  return m;
}

TEST(Dynamics, LinearisedModesOfTable1) {
  // Table 1's suspension is stiff (docs/PAPER.md: bounce and pitch in the 3-5
  // Hz range): the paper's reduced model (J_w = 0 on the road) has 4.1 Hz
  // bounce and a 2.2 Hz pitch mode (held to the ground line by the band's
  // friction), and the regularised slip as a fast real mode.
  const ChassisModes paper = linearised_chassis_modes(false);
  ASSERT_EQ(paper.hz.size(), 2u);
  // 2.19 and 4.14 Hz are trackride's own figures (regression values).
  EXPECT_NEAR(paper.hz[0], 2.19, 0.05);
  EXPECT_NEAR(paper.hz[1], 4.14, 0.05);
  // An independent reference for the bounce: the torsion bars alone as
  // vertical springs k_tb / (l cos theta)^2 under the whole mass, 4.10 Hz; the
  // band and the bars' preload (the sin theta term of d(load)/dy) add 1 %.
  const double bars_hz = std::sqrt(paper.bars_stiffness_N_per_m / paper.total_mass_kg) / (2 * M_PI);
  EXPECT_NEAR(paper.hz[1], bars_hz, 0.03 * bars_hz);
  EXPECT_LT(paper.fastest, -500.0);  // the slip mode that limits explicit steps
}

TEST(Dynamics, WheelInertiaOnTheRoadIsAnAddedMassInBounce) {
  // A wheel held on a flat road turns with theta'' = y'' / (l cos theta), so
  // its arm's inertia J_w loads the chassis like a mass J_w / (l cos theta)^2
  // at the pivot: the bounce frequency falls by sqrt(m / (m + that mass)).
  const ChassisModes paper = linearised_chassis_modes(false);
  const ChassisModes with = linearised_chassis_modes(true);
  ASSERT_EQ(with.hz.size(), 2u);
  const double predicted = paper.hz[1] * std::sqrt(with.total_mass_kg / (with.total_mass_kg + with.added_mass_kg));
  EXPECT_GT(with.added_mass_kg, 0.1 * with.total_mass_kg);  // 190 kg wheels on 0.46 m arms: a lot
  EXPECT_NEAR(with.hz[1], predicted, 0.02 * predicted);
  EXPECT_LT(with.hz[0], paper.hz[0]);  // pitch, too, carries the wheels' inertia
}

TEST(Dynamics, StartsInEquilibriumOnASineRoad) {
  const Scenario s = scenario({{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.15}},
                              0.0, 1.0);
  const Built b = build(s);
  const InitialState start = static_equilibrium(*b.model, 3.0, 0.0);
  Evaluation ev = b.model->make_evaluation();
  ASSERT_TRUE(b.model->evaluate(start.y.data(), start.modes, ev));
  EXPECT_NEAR(ev.chassis_acc.y(), 0.0, 1e-9);
  EXPECT_NEAR(ev.pitch_acc, 0.0, 1e-9);
}

TEST(Dynamics, TranslatingTheRoadTranslatesTheResponse) {
  const auto run = [](double height) {  // tight tolerances: compare physics, not step control
    return run_scenario(scenario({{"type", "flat"}, {"height_m", height}}, 30.0, 1.0,
                                 {"solver.rtol=1e-10", "solver.atol=1e-12"}));
  };
  const RunArtifacts a = run(0.0), b = run(0.7);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    EXPECT_NEAR(b.rows[k][2] - a.rows[k][2], 0.7, 1e-8);  // y_m
    EXPECT_NEAR(b.rows[k][3], a.rows[k][3], 1e-8);        // pitch
  }
}

// 5 s on a flat road at 30 km/h, tight enough that the start-up slip
// transient decays below the noise floor, and the pipeline at the end.
struct SteadyRun {
  Scenario scenario;
  RunResult result;
  Evaluation end;
};
SteadyRun steady_flat_run(std::vector<std::string> overrides = {}) {
  SteadyRun run{scenario({{"type", "flat"}}, 30.0, 5.0, std::move(overrides)), {}, {}};
  const Built b = build(run.scenario);
  const InitialState start = static_equilibrium(*b.model, 0.0, run.scenario.speed_mps());
  SolverOptions tight;
  tight.rtol = 1e-10;
  tight.atol = 1e-12;
  run.result = simulate(*b.model, start, 5.0, 0.5, tight);
  run.end = b.model->make_evaluation();
  const Sample& end = run.result.samples.back();
  EXPECT_TRUE(b.model->evaluate(end.y.data(), end.modes, run.end));
  return run;
}

TEST(Dynamics, SprocketPowerEqualsDissipationAtConstantSpeed) {
  const SteadyRun run = steady_flat_run();
  const Scenario& s = run.scenario;
  const Evaluation& ev = run.end;
  const double vx = run.result.samples.back().y[3];
  ASSERT_NEAR(ev.chassis_acc.x(), 0.0, 1e-7);  // steady
  EXPECT_GT(ev.sprocket_power_W, 0.0);
  EXPECT_NEAR(ev.sprocket_power_W, ev.dissipated_W, 1e-6 * ev.sprocket_power_W);
  // Traction balances the horizontal damping; the torque is
  // (traction + idler loss) R_spr, the band tightest next to the sprocket.
  double traction = 0;
  for (const WheelState& w : ev.wheels) traction += w.friction_N;
  EXPECT_NEAR(traction, s.vehicle.damping_x_Ns_per_m * vx, 1e-6 * traction);
  const double idler = s.vehicle.idler_friction_moment_Nm / s.vehicle.idler_radius_m;
  EXPECT_NEAR(ev.sprocket_torque_Nm, (traction + idler) * s.vehicle.sprocket_radius_m, 1e-9);
  for (std::size_t j = 1; j < ev.tension_N.size(); ++j)
    EXPECT_LT(ev.tension_N[j], ev.tension_N[0]);
  // The band slips backwards under the wheels by a little.
  EXPECT_LT(vx, s.speed_mps());
  EXPECT_GT(vx, 0.99 * s.speed_mps());
}

TEST(Dynamics, SprocketPowerEqualsDissipationWithASlackSpan) {
  // 100 N of pretension against about 870 N of traction and idler loss: the
  // steady band must go slack somewhere ahead of the sprocket.
  const SteadyRun run = steady_flat_run({"vehicle.track.pretension_N=100"});
  const Scenario& s = run.scenario;
  const Evaluation& ev = run.end;
  ASSERT_NEAR(ev.chassis_acc.x(), 0.0, 1e-7);
  ASSERT_GE(ev.slack.span, 0);
  EXPECT_EQ(ev.tension_N[ev.slack.span], 0.0);
  EXPECT_GT(ev.slack.length_m, 0.0);
  for (double t : ev.tension_N) EXPECT_GE(t, 0.0);
  EXPECT_GT(ev.sprocket_power_W, 0.0);
  EXPECT_NEAR(ev.sprocket_power_W, ev.dissipated_W, 1e-6 * ev.sprocket_power_W);
  // The tension differences are the friction and the idler loss, as when taut.
  double traction = 0;
  for (const WheelState& w : ev.wheels) traction += w.friction_N;
  const double idler = s.vehicle.idler_friction_moment_Nm / s.vehicle.idler_radius_m;
  EXPECT_NEAR(ev.sprocket_torque_Nm, (traction + idler) * s.vehicle.sprocket_radius_m, 1e-9);
  EXPECT_NEAR(run.result.band.slack_time_s, 5.0, 0.05);  // slack from the start on
}

TEST(Dynamics, SlackBandOnAPit) {
  // The 30 km/h pit at 2 kN of pretension: spans go slack and taut again.
  const nlohmann::json pit = {{"type", "pit"}, {"depth_m", 2.0}, {"sigma2_m2", 0.5}, {"center_m", 10.0}};
  const RunArtifacts run = run_scenario(scenario(pit, 30.0, 3.5, {"vehicle.track.pretension_N=2000"}));
  ASSERT_TRUE(run.summary.complete) << run.summary.failure;
  EXPECT_GE(run.summary.min_tension_N, 0.0);
  EXPECT_GT(run.summary.slack_time_s, 0.01);
  EXPECT_LT(run.summary.slack_time_s, 3.5);
  EXPECT_GT(run.summary.max_slack_m, 0.0);
  // At every sample: no span below 0, and where one is at 0 the band is
  // longer than its stretched path by what that span holds.
  const Model& model = *run.model;
  Evaluation ev = model.make_evaluation();
  int slack_samples = 0;
  for (const Sample& smp : run.result.samples) {
    ASSERT_TRUE(model.evaluate(smp.y.data(), smp.modes, ev));
    double stretch_m = 0;
    for (std::size_t k = 0; k < ev.tension_N.size(); ++k) {
      ASSERT_GE(ev.tension_N[k], 0.0) << "t = " << smp.t_s << ", span " << k + 1;
      stretch_m += ev.tension_N[k] * ev.band.segment_m[k] / model.vehicle().track_axial_stiffness_N;
    }
    const double needed_m = ev.band.total_m - model.unstretched_band_length_m();
    if (ev.slack.span < 0) {
      EXPECT_NEAR(stretch_m, needed_m, 1e-9);  // eq 13
      continue;
    }
    ++slack_samples;
    EXPECT_EQ(ev.tension_N[ev.slack.span], 0.0);
    EXPECT_NEAR(ev.slack.length_m, stretch_m - needed_m, 1e-9);
    EXPECT_GE(ev.slack.length_m, 0.0);
  }
  EXPECT_GT(slack_samples, 0);
}

TEST(Dynamics, LongWavesAreFollowed) {
  // 50 m waves at 30 km/h (0.17 Hz) are far below the 3-5 Hz modes.
  const RunArtifacts run = run_scenario(scenario(
      {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.02}}, 30.0, 14.0,
      {"amplitude_after_s=2"}));
  const double ptp = run.summary.vertical_amplitude_m;
  EXPECT_NEAR(ptp, 0.1, 0.003);
  EXPECT_EQ(run.summary.contact_switches, 0);
}

TEST(Dynamics, AmplitudesDoNotDependOnTheOutputGrid) {
  // Extremes come from the driver's own 1 ms grid on the stepper's dense
  // output: a 0.2 s output interval, or one equal to the duration, gives
  // Fig 4's amplitude (sampling every 0.2 s alone would miss it by 11 %).
  const nlohmann::json road = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.15}};
  auto run = [&](const char* interval) {
    return run_scenario(scenario(road, 60.0, 4.0, {"amplitude_after_s=1", std::string("output_interval_s=") + interval}))
        .summary;
  };
  const RunSummary fine = run("0.005"), coarse = run("0.2"), single = run("4");
  for (const RunSummary* r : {&coarse, &single}) {
    EXPECT_NEAR(r->vertical_amplitude_m, fine.vertical_amplitude_m, 1e-4 * fine.vertical_amplitude_m);
    EXPECT_NEAR(r->pitch_amplitude_rad, fine.pitch_amplitude_rad, 1e-4 * fine.pitch_amplitude_rad);
    EXPECT_NEAR(r->min_y_m, fine.min_y_m, 1e-6);
    EXPECT_NEAR(r->max_abs_pitch_rad, fine.max_abs_pitch_rad, 1e-6);
  }
  EXPECT_GT(fine.vertical_amplitude_m, 0.13);  // Fig 4: 0.149 m (0.139 m in the full model at k = 1e9)
  // So do the ride metrics, from the same grid (the driver of Table 1's vehicle).
  for (const RunSummary* r : {&coarse, &single}) {
    ASSERT_EQ(r->ride.size(), 1u);
    const AxisMetrics &a = r->ride[0].second.vertical, &b = fine.ride[0].second.vertical;
    EXPECT_NEAR(a.aw_rms_mps2, b.aw_rms_mps2, 1e-4 * b.aw_rms_mps2);
    EXPECT_NEAR(a.vdv_mps175, b.vdv_mps175, 1e-4 * b.vdv_mps175);
    EXPECT_NEAR(a.absorbed_power_W, b.absorbed_power_W, 2e-4 * b.absorbed_power_W);
    EXPECT_NEAR(a.peak_accel_g, b.peak_accel_g, 1e-4 * b.peak_accel_g);
    EXPECT_NEAR(r->ride[0].second.duration_s, 3.0, 1e-3);  // 1 to 4 s, to within a sample
  }
  EXPECT_GT(fine.ride[0].second.vertical.aw_rms_mps2, 0.5);
}

TEST(Dynamics, FrictionRegularisationHasConverged) {
  const nlohmann::json road = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.15}};
  const double a = run_scenario(scenario(road, 60.0, 4.0, {"amplitude_after_s=1"}))
                       .summary.vertical_amplitude_m;
  const double b = run_scenario(scenario(road, 60.0, 4.0, {"amplitude_after_s=1",
                                         "vehicle.track.friction_slip_speed_mps=0.003"}))
                       .summary.vertical_amplitude_m;
  EXPECT_NEAR(a, b, 0.015 * a);  // default slip speed 0.01 m/s against 0.003 m/s
}

TEST(Dynamics, PitIsCrossedWithLiftOffsAndLandings) {
  const Scenario s = scenario({{"type", "pit"}, {"depth_m", 2.0}, {"sigma2_m2", 0.5},
                               {"center_m", 10.0}}, 30.0, 3.5);
  const RunArtifacts run = run_scenario(s);
  const auto& rows = run.rows;
  // One row per output instant, t = k dt, switches or not (the default dt is 0.01 s).
  ASSERT_EQ(rows.size(), 351u);
  for (std::size_t k = 0; k < rows.size(); ++k) ASSERT_NEAR(rows[k][0], 0.01 * k, 1e-9);
  // Every wheel leaves the road over the pit and is back on it at the end.
  for (int i = 1; i <= 6; ++i) {
    const auto col = std::find(run.columns.begin(), run.columns.end(), "contact" + std::to_string(i)) -
                     run.columns.begin();
    bool airborne = false;
    for (const auto& row : rows) airborne |= row[col] == 0.0;
    EXPECT_TRUE(airborne) << "wheel " << i;
    EXPECT_EQ(rows.back()[col], 1.0) << "wheel " << i;
  }
  EXPECT_GE(run.summary.contact_switches, 12);
  EXPECT_GT(run.summary.final_x_m, 10.0 + 5.0);  // across, rear wheel included
  EXPECT_GE(run.summary.min_normal_force_N, 0.0);
  // Back on flat ground at its flat-road height, well above the pit floor.
  const RunArtifacts flat = run_scenario(scenario({{"type", "flat"}}, 30.0, 0.5));
  EXPECT_NEAR(rows.back()[2], flat.rows.front()[2], 0.02);
  EXPECT_GT(run.summary.min_y_m, 0.5);
}

TEST(Dynamics, FasterPitCrossingDisturbsLess) {
  // Fig 8: at 30 km/h the vehicle flies over the pit and moves less than at 10.
  const nlohmann::json pit = {{"type", "pit"}, {"depth_m", 2.0}, {"sigma2_m2", 0.5}, {"center_m", 10.0}};
  const RunArtifacts slow = run_scenario(scenario(pit, 10.0, 9.0));
  const RunArtifacts fast = run_scenario(scenario(pit, 30.0, 3.5));
  EXPECT_LT(fast.summary.vertical_amplitude_m,
            slow.summary.vertical_amplitude_m);
  EXPECT_LT(fast.summary.max_abs_pitch_rad,
            slow.summary.max_abs_pitch_rad);
}

TEST(Dynamics, FallingIntoARoadStopsWithAReason) {
  // A pit 2.4 m deep and 4 m wide at 20 km/h swallows the vehicle. The model
  // has no hull contact and this vehicle no bump stops, so it must stop, saying when and
  // why, rather than integrate nonsense.
  const Scenario s = scenario({{"type", "pit"}, {"depth_m", 2.41}, {"sigma2_m2", 1.82},
                               {"center_m", 8.0}}, 20.0, 3.0);
  const RunArtifacts run = run_scenario(s);
  const std::string& m = run.failure;
  EXPECT_NE(m.find("solver failed at t = "), std::string::npos) << m;
  EXPECT_NE(m.find("swings past vertical"), std::string::npos) << m;
  EXPECT_NE(m.find("wheel modes: 1 "), std::string::npos) << m;
  EXPECT_GT(run.failure_t_s, 2.0);
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  // What was computed is kept, up to the failure, and marked incomplete.
  EXPECT_FALSE(run.summary.complete);
  EXPECT_EQ(run.summary.failure, m);
  ASSERT_FALSE(run.rows.empty());
  EXPECT_LE(run.rows.back()[0], run.failure_t_s);
  EXPECT_GT(run.rows.back()[0], run.failure_t_s - 0.02);
}

TEST(Dynamics, SolverMethodsAgree) {
  // Every method at its defaults within 1e-3 of a tight run (Adams at rtol
  // 1e-8), and trackride's own steppers and BDF at tight tolerances within
  // 1e-5 of it: the amplitude is the model's, not the solver's.
  const nlohmann::json road = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.2}};
  auto amplitude = [&](std::vector<std::string> solver) {
    solver.push_back("amplitude_after_s=2");
    return run_scenario(scenario(road, 30.0, 5.0, solver)).summary.vertical_amplitude_m;
  };
  const double tight = amplitude({"solver.method=\"adams\"", "solver.rtol=1e-8", "solver.atol=1e-10"});
  for (const char* method : {"auto", "dopri", "ark4", "ark5", "adams", "bdf", "erk"})
    EXPECT_NEAR(amplitude({std::string("solver.method=\"") + method + "\""}), tight, 1e-3 * tight) << method;
  for (const char* method : {"auto", "ark4", "ark5"})
    EXPECT_NEAR(amplitude({std::string("solver.method=\"") + method + "\"", "solver.rtol=1e-9", "solver.atol=1e-11"}),
                tight, 1e-5 * tight)
        << method;
  EXPECT_NEAR(amplitude({"solver.method=\"bdf\"", "solver.rtol=1e-9", "solver.atol=1e-11"}), tight, 1e-5 * tight);
  EXPECT_NEAR(amplitude({"solver.method=\"dopri\"", "solver.rtol=1e-9", "solver.atol=1e-11"}), tight, 1e-5 * tight);
  EXPECT_NEAR(amplitude({"solver.method=\"dopri\"", "solver.rtol=1e-9", "solver.atol=1e-11",
                         "solver.airborne_rate_tolerance_scale=1"}),
              tight, 1e-5 * tight);
}

// "auto" (MODEL.md s13): where the friction's slip mode holds dopri's step
// (Table 2's smooth 0.05 1/m road) the run is handed to ark4 and costs about
// half dopri's evaluations (8840 against 17 793); where accuracy holds it
// (the 0.5 1/m road, 4.2 Hz of wheels lifting off) dopri keeps the run, bit
// for bit; on the 0.2 1/m road the regimes alternate and the run is handed
// over and back. Each gives dopri's amplitude to within both tolerances.
TEST(Dynamics, AutoRunsArk4WhereTheSlipModeHoldsDopriAndDopriElsewhere) {
  auto run = [](double frequency_per_m, const char* method) {
    const nlohmann::json road = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", frequency_per_m}};
    RunArtifacts r = run_scenario(scenario(road, 30.0, 10.0, {std::string("solver.method=") + method}));
    EXPECT_EQ(r.failure, "");
    return r;
  };
  auto evaluations = [](const RunArtifacts& r) {
    return r.summary.stats.rhs_evaluations + r.summary.stats.root_evaluations;
  };
  {
    const RunArtifacts a = run(0.05, "auto"), d = run(0.05, "dopri");
    EXPECT_GE(a.summary.stats.method_handovers, 1);
    EXPECT_LT(evaluations(a), 0.6 * evaluations(d));
    EXPECT_NEAR(a.summary.vertical_amplitude_m, d.summary.vertical_amplitude_m, 1e-5 * d.summary.vertical_amplitude_m);
  }
  {
    const RunArtifacts a = run(0.5, "auto"), d = run(0.5, "dopri");
    EXPECT_EQ(a.summary.stats.method_handovers, 0);
    EXPECT_EQ(a.summary.stats.steps, d.summary.stats.steps);
    EXPECT_EQ(a.rows, d.rows);
  }
  {
    const RunArtifacts a = run(0.2, "auto"), d = run(0.2, "dopri");
    EXPECT_GE(a.summary.stats.method_handovers, 2);  // to ark4 and back
    EXPECT_EQ(a.summary.stats.contact_switches, d.summary.stats.contact_switches);
    EXPECT_NEAR(a.summary.vertical_amplitude_m, d.summary.vertical_amplitude_m, 1e-4 * d.summary.vertical_amplitude_m);
  }
}

// The traditional model on trackride's linearly implicit pairs, which take
// every penalty arm's rate into their Jacobian (MODEL.md s13): within 1e-3
// of BDF at rtol 1e-9, as the reduced model's methods are of their tight run.
TEST(Dynamics, TheTraditionalModelOnTheImplicitPairsAgreesWithBdf) {
  const nlohmann::json road = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.2}};
  auto amplitude = [&](std::vector<std::string> solver) {
    solver.insert(solver.end(), {"model=full", "amplitude_after_s=1"});
    const RunArtifacts run = run_scenario(scenario(road, 30.0, 2.0, solver));
    EXPECT_EQ(run.failure, "");
    return run.summary.vertical_amplitude_m;
  };
  const double tight = amplitude({"solver.method=\"bdf\"", "solver.rtol=1e-9", "solver.atol=1e-11"});
  for (const char* method : {"ark4", "ark5"})
    EXPECT_NEAR(amplitude({std::string("solver.method=\"") + method + "\""}), tight, 1e-3 * tight) << method;
}

// BDF from rest: on the 0.5 1/m road the front arm hangs (wheel 1 airborne)
// and its rate starts at zero, as do the chassis rates. CVODE's own
// difference quotients gave those states increments near 1e-22 at the first
// step, below the rounding of f, and kept the noisy Jacobian for many steps:
// BDF drifted 3.5e-4 rad off the arm's angle within 10 ms at rtol 1e-7 with
// every error test passed, and failed at rtol 1e-9 (docs/MODEL.md s13).
TEST(Dynamics, BdfFollowsTheHangingArmFromRest) {
  const nlohmann::json road = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.5}};
  auto alpha1 = [&](std::vector<std::string> solver) {
    solver.push_back("output_interval_s=0.0005");
    const RunArtifacts run = run_scenario(scenario(road, 30.0, 0.01, solver));
    EXPECT_EQ(run.failure, "");
    const auto column = std::find(run.columns.begin(), run.columns.end(), "alpha1_rad") - run.columns.begin();
    std::vector<double> a;
    for (const std::vector<double>& row : run.rows) a.push_back(row[static_cast<std::size_t>(column)]);
    return a;
  };
  const std::vector<double> exact = alpha1({"solver.method=\"dopri\"", "solver.rtol=1e-11", "solver.atol=1e-13"});
  ASSERT_EQ(exact.size(), 21u);
  EXPECT_GT(exact.back() - exact.front(), 5e-4);  // the arm swings down
  for (const char* rtol : {"1e-7", "1e-9"}) {
    const std::vector<double> bdf =
        alpha1({"solver.method=\"bdf\"", std::string("solver.rtol=") + rtol, "solver.atol=1e-11"});
    ASSERT_EQ(bdf.size(), exact.size()) << rtol;
    for (std::size_t k = 0; k < exact.size(); ++k) EXPECT_NEAR(bdf[k], exact[k], 2e-8) << rtol << ", sample " << k;
  }
}

TEST(Dynamics, AnyNumberOfRoadWheels) {
  // Table 1's vehicle with wheels taken away: N = 4 (wheels 2 and 5 removed)
  // and N = 2 (only the end wheels). Statics, the power balance and a sine
  // run with lift-offs must hold for every N >= 2.
  for (const std::string pivots : {"[[-2.1,-0.77],[-0.66,-0.77],[-0.22,-0.77],[2.1,-0.77]]",
                                   "[[-2.1,-0.77],[2.1,-0.77]]"}) {
    const std::vector<std::string> set{"vehicle.road_wheels.pivot_positions_m=" + pivots};
    const Scenario rest = scenario({{"type", "flat"}}, 0.0, 1.0, set);
    const int n = rest.vehicle.wheel_count();
    const Built b = build(rest);
    const InitialState start = static_equilibrium(*b.model, 0.0, 0.0);
    Evaluation ev = b.model->make_evaluation();
    ASSERT_TRUE(b.model->evaluate(start.y.data(), start.modes, ev));
    double loads = 0;
    for (const WheelState& w : ev.wheels) loads += w.load_N;
    const double weight = rest.vehicle.total_mass_kg() * rest.vehicle.gravity_mps2;
    EXPECT_NEAR(loads, weight, 1e-6 * weight) << n << " wheels";
    EXPECT_EQ(ev.tension_N.size(), static_cast<std::size_t>(n + 2));

    const RunArtifacts flat = run_scenario(scenario({{"type", "flat"}}, 30.0, 5.0, set));
    const auto& last = flat.rows.back();
    const double torque = last[7 + 4 * n + n + 2];  // sprocket_torque_Nm, before the driver's two columns
    EXPECT_GT(torque, 0.0) << n << " wheels";
    EXPECT_EQ(flat.columns.size(), 7u + 4u * n + (n + 2u) + 1u + 2u);  // alpha, contact, mode, load; the driver

    const RunArtifacts sine = run_scenario(scenario(
        {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.15}}, 60.0, 4.0, set));
    EXPECT_GT(sine.summary.vertical_amplitude_m, 0.02) << n << " wheels";
    EXPECT_GE(sine.summary.min_normal_force_N, 0.0) << n << " wheels";
  }
}

// The track on flat ground lies straight between the wheels' contact
// points, as the paper's band does: with the ground on, every sample is the
// same to the last bit, in both models.
TEST(Dynamics, TrackOnFlatGroundIsThePapersStraightBand) {
  for (const char* model : {"reduced", "full"}) {
    const std::vector<std::string> m = {std::string("model=") + model};
    std::vector<std::string> on = m;
    on.push_back("track_on_ground=true");
    const RunArtifacts a = run_scenario(scenario({{"type", "flat"}}, 30.0, 2.0, m));
    const RunArtifacts b = run_scenario(scenario({{"type", "flat"}}, 30.0, 2.0, on));
    ASSERT_TRUE(a.failure.empty() && b.failure.empty()) << a.failure << b.failure;
    ASSERT_EQ(a.rows.size(), b.rows.size());
    for (std::size_t k = 0; k < a.rows.size(); ++k) ASSERT_EQ(a.rows[k], b.rows[k]) << model << " row " << k;
    EXPECT_EQ(b.summary.max_ground_force_N, 0.0);
  }
}

// The M113 standing with a 3 cm half-round under the middle of the span
// between wheels 3 and 4, clear of both wheels: the tensioned track drapes
// over it and the bump carries part of the weight, so that the road wheels'
// loads and the ground's force on the band together balance it (eqs 1-2 at
// rest, vertically; the bump's horizontal push is not held at rest, as the
// vehicle is free to roll). Without the track on the ground the wheels carry
// it all.
TEST(Dynamics, TheTrackOnABumpCarriesPartOfTheWeight) {
  const nlohmann::json bump = {{"type", "half_round"}, {"height_m", 0.03}, {"center_m", 0.335}};
  for (const bool ground : {false, true}) {
    const Scenario s = scenario(bump, 0.0, 1.0, {std::string("track_on_ground=") + (ground ? "true" : "false")},
                                "vehicles/m113.json");
    const Built b = build(s);
    const InitialState start = static_equilibrium(*b.model, 0.0, 0.0);
    Evaluation ev = b.model->make_evaluation();
    ASSERT_TRUE(b.model->evaluate(start.y.data(), start.modes, ev));
    Vec2 support = ev.ground_force;
    for (const WheelState& w : ev.wheels) support += w.road_force;
    const double weight = s.vehicle.total_mass_kg() * s.vehicle.gravity_mps2;
    EXPECT_NEAR(support.y(), weight, 1e-6 * weight) << ground;
    EXPECT_NEAR(ev.pitch_acc, 0.0, 1e-9);
    if (ground) {
      // The band turns by about 2 x 0.03 / 0.17 rad over the bump at about
      // 2e5 N: tens of kN, taken from the wheels.
      EXPECT_GT(ev.ground_force.y(), 0.1 * weight);
    } else {
      EXPECT_EQ(ev.ground_force.y(), 0.0);
    }
  }
}

// Compliant wheels in the reduced model (penetration measured from the
// trajectory, docs/MODEL.md s8c) are the traditional model's penalty contact
// with the same spring and damper: the M113 with 2e6 N/m under its wheels on
// a 4 m sine at 20 km/h, both models, the track on the ground or not, agree
// in heave and pitch to 1e-3.
TEST(Dynamics, CompliantWheelsAreTheTraditionalModelsPenaltyContact) {
  const nlohmann::json sine = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.25}};
  for (const char* ground : {"track_on_ground=false", "track_on_ground=true"}) {
    RunSummary by[2];
    for (int full = 0; full < 2; ++full) {
      std::vector<std::string> o = {ground, full ? "model=full" : "model=reduced", "amplitude_after_s=3"};
      const RunArtifacts r = run_scenario(scenario(sine, 20.0, 6.0, o, "vehicles/m113_fielded.json"));
      ASSERT_TRUE(r.failure.empty()) << r.failure;
      EXPECT_TRUE(r.summary.wheel_compliance);
      by[full] = r.summary;
    }
    EXPECT_NEAR(by[0].vertical_amplitude_m, by[1].vertical_amplitude_m, 1e-3 * by[1].vertical_amplitude_m) << ground;
    EXPECT_NEAR(by[0].pitch_amplitude_rad, by[1].pitch_amplitude_rad, 1e-3 * by[1].pitch_amplitude_rad) << ground;
  }
}

TEST(Tension, StructuredSolveMatchesDenseLu) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 6;
  BandPath band;
  band.resize(n + 2);
  band.total_m = 0;
  for (auto& s : band.segment_m) band.total_m += (s = 1.0 + u(rng));
  std::vector<WheelLoadTerms> w(n);
  for (int i = 0; i < n; ++i)
    w[i] = {i != 2, -0.4 + 0.05 * u(rng), 0.3 * u(rng), 0.2 * u(rng), 0.2 * u(rng), 5e3 * u(rng),
            i == 2 ? 700.0 : 0.0};  // wheel 3: a penalty wheel's friction, given
  for (const bool front_drive : {false, true}) {
    TensionInputs in{8e5, band.total_m - 0.5, 40.0, std::nullopt, front_drive};
    TensionWorkspace ws;
    ws.resize(n);
    std::vector<double> t(n + 2), load(n);
    BandSlack slack;
    ASSERT_TRUE(solve_tension_and_loads(w, band, in, ws, t, load, slack));
    ASSERT_EQ(slack.span, -1);  // 50 kN of mean tension: every span taut, eq 13 holds
    // Residuals of the original equations, each written out independently.
    double stretch = 0;
    for (int k = 0; k < n + 2; ++k) stretch += t[k] * band.segment_m[k] / in.axial_stiffness_N;
    EXPECT_NEAR(stretch, band.total_m - in.unstretched_length_m, 1e-12);  // eq 13
    for (int i = 0; i < n; ++i) {
      const double friction = w[i].loaded ? w[i].phi * load[i] : w[i].given_friction_N;
      EXPECT_NEAR(t[i + 1], t[i] - friction, 1e-9);                        // eq 3 corrected
      if (w[i].loaded)
        EXPECT_NEAR(w[i].a * load[i] + w[i].b * t[i] + w[i].c * t[i + 1] + w[i].m_known, 0.0, 1e-8);
      else
        EXPECT_EQ(load[i], 0.0);                                           // eq 20: F_N = 0
    }
    if (front_drive)
      EXPECT_NEAR(t[n + 1], t[0] + in.idler_jump_N, 1e-9);  // eq 12 at a rear idler
    else
      EXPECT_NEAR(t[n + 1], t[n] - in.idler_jump_N, 1e-9);  // eq 12 corrected, front idler
  }
}

// The unilateral band against brute force: for each span k in turn, the
// dense system with eq 13 replaced by T_k = 0 (Eigen LU); exactly one of
// them leaves no span in compression and the band at least as long as its
// stretch needs, and the structured solve must be that one.
TEST(Tension, SlackSpanMatchesBruteForce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 6, spans = n + 2, unknowns = 2 * n + 2;
  int slack_cases = 0;
  for (int trial = 0; trial < 200; ++trial) {
    BandPath band;
    band.resize(spans);
    band.total_m = 0;
    for (auto& s : band.segment_m) band.total_m += (s = 1.0 + u(rng));
    std::vector<WheelLoadTerms> w(n);
    for (int i = 0; i < n; ++i)
      w[i] = {i != 2, -0.4 + 0.05 * u(rng), 0.5 * u(rng), 0.2 * u(rng), 0.2 * u(rng), 2e4 * u(rng),
              i == 2 ? 3e3 * u(rng) : 0.0};
    // Stretch for a mean tension from 0 to 20 kN against friction offsets of
    // tens of kN.
    TensionInputs in{8e5, band.total_m - 0.1 * (1.0 + u(rng)), 40.0 * u(rng), std::nullopt, trial % 2 == 1};
    TensionWorkspace ws;
    ws.resize(n);
    std::vector<double> t(spans), load(n);
    BandSlack slack;
    ASSERT_TRUE(solve_tension_and_loads(w, band, in, ws, t, load, slack));
    for (double tk : t) EXPECT_GE(tk, 0.0);  // a band cannot push
    double stretch_m = 0;
    for (int k = 0; k < spans; ++k) stretch_m += t[k] * band.segment_m[k] / in.axial_stiffness_N;
    if (slack.span < 0) {
      EXPECT_NEAR(stretch_m, band.total_m - in.unstretched_length_m, 1e-12);  // eq 13
      continue;
    }
    ++slack_cases;
    EXPECT_EQ(t[slack.span], 0.0);
    EXPECT_NEAR(slack.length_m, stretch_m - (band.total_m - in.unstretched_length_m), 1e-12);
    EXPECT_GE(slack.length_m, 0.0);
    int feasible = 0;
    for (int k = 0; k < spans; ++k) {
      // x = [T_1 .. T_{N+2}, N_1 .. N_N]
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(unknowns, unknowns);
      Eigen::VectorXd b = Eigen::VectorXd::Zero(unknowns);
      int row = 0;
      for (int i = 0; i < n; ++i, ++row) {  // eq 3 corrected across wheel i
        a(row, i + 1) = 1.0;
        a(row, i) = -1.0;
        if (w[i].loaded) a(row, spans + i) = w[i].phi;
        else b(row) = -w[i].given_friction_N;
      }
      if (in.drive_at_front) {  // eq 12 at a rear idler
        a(row, n + 1) = 1.0;
        a(row, 0) = -1.0;
        b(row++) = in.idler_jump_N;
      } else {  // eq 12 corrected, front idler
        a(row, n + 1) = 1.0;
        a(row, n) = -1.0;
        b(row++) = -in.idler_jump_N;
      }
      for (int i = 0; i < n; ++i, ++row) {  // eq 19, or N_i = 0
        a(row, spans + i) = w[i].loaded ? w[i].a : 1.0;
        if (!w[i].loaded) continue;
        a(row, i) = w[i].b;
        a(row, i + 1) = w[i].c;
        b(row) = -w[i].m_known;
      }
      a(row, k) = 1.0;  // span k slack
      const Eigen::VectorXd x = a.fullPivLu().solve(b);
      double x_stretch = 0, x_min = 0;
      for (int j = 0; j < spans; ++j) {
        x_stretch += x(j) * band.segment_m[j] / in.axial_stiffness_N;
        x_min = std::min(x_min, x(j));
      }
      if (x_min < -1e-6 || x_stretch < band.total_m - in.unstretched_length_m - 1e-12) continue;
      ++feasible;
      EXPECT_EQ(k, slack.span);
      for (int j = 0; j < spans; ++j) EXPECT_NEAR(t[j], x(j), 1e-6);
      for (int i = 0; i < n; ++i) EXPECT_NEAR(load[i], x(spans + i), 1e-6);
    }
    EXPECT_EQ(feasible, 1);
  }
  EXPECT_GT(slack_cases, 50);  // the draw exercises both branches
  EXPECT_LT(slack_cases, 200);
}

}  // namespace
}  // namespace trackride

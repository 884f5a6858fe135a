// `trackride validate`: the reduced model beside the traditional one, written
// as CSV tables and a Markdown report (optionally spliced into a document).
#include "validate.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "trackride/output.hpp"
#include "trackride/validation.hpp"

namespace {

namespace fs = std::filesystem;
using trackride::Scenario;

const char* kBegin = "<!-- trackride validate: begin -->";
const char* kEnd = "<!-- trackride validate: end -->";

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// A scenario of the study, stopped by the command's stop flag like a run.
Scenario load(const ValidateOptions& o, const std::string& path) {
  Scenario s = trackride::load_scenario(path, o.sets, o.stop);
  s.solver.stop_signal = o.stop;
  return s;
}

std::string table2_scenario(const std::string& dir, double frequency) {
  const char* name = frequency < 0.1 ? "table2_sine005_30kmh.json"
                     : frequency < 0.3 ? "table2_sine02_30kmh.json" : "table2_sine05_30kmh.json";
  return (fs::path(dir) / name).string();
}

}  // namespace

int validate_command(const ValidateOptions& o) {
  const trackride::DirectoryLock lock(o.out_dir);  // created if missing; one writer at a time
  std::ostringstream md, table_csv, conv_csv, speed_csv;
  md << kBegin << "\n\n_Written by `trackride validate` (" << o.repeats
     << " repeats per timing, best kept); times are integration only, measured in one run "
        "on one machine._\n\n";
  if (!o.sets.empty()) {
    md << "_Every scenario overridden by:";
    for (const auto& set : o.sets) md << " `" << set << "`";
    md << " (not the paper's settings)._\n\n";
  }

  // Table 2 side by side, default tolerances.
  table_csv << "frequency_per_m,reduced_amplitude_m,full_amplitude_m,paper_reduced_amplitude_m,"
               "paper_traditional_amplitude_m,reduced_integration_s,full_integration_s,"
               "time_ratio_full_over_reduced,reduced_trajectory_build_s,reduced_switches,"
               "full_contact_changes,reduced_paper_model_amplitude_m\n";
  md << "### Table 2: both models at their default settings\n\n"
     << "30 km/h, A = 0.05 m, 10 s, peak-to-peak of y_c after 2 s. Full model: road "
        "stiffness 1e7 N/m, damping 5e4 N s/m, BDF; reduced: auto (the default), the wheel inertia on the road (the "
        "default); beside it the paper's reduced model (eq 19, `reduced.wheel_inertia` false). Both rtol 1e-6.\n\n"
     << "| omega (1/m) | reduced (m) | reduced, paper's eq 19 (m) | full (m) | paper reduced | paper traditional | "
        "reduced time (s) | full time (s) | full / reduced |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& paper : trackride::paper_table2()) {
    const Scenario s = load(o, table2_scenario(o.scenario_dir, paper.frequency_per_m));
    Scenario paper_model = s;
    paper_model.wheel_inertia_on_road = false;
    const Scenario full = trackride::as_full_model(s);
    const auto r = trackride::run_model(s, o.repeats);
    const auto p = trackride::run_model(paper_model);
    const auto f = trackride::run_model(full, o.repeats);
    const double ratio = f.integration_s / r.integration_s;
    table_csv << paper.frequency_per_m << ',' << r.vertical_amplitude_m << ',' << f.vertical_amplitude_m
              << ',' << paper.reduced_amplitude_m << ',' << paper.traditional_amplitude_m << ','
              << r.integration_s << ',' << f.integration_s << ',' << ratio << ','
              << r.trajectory_build_s << ',' << r.contact_switches << ',' << f.contact_switches << ','
              << p.vertical_amplitude_m << '\n';
    md << "| " << paper.frequency_per_m << " | " << fmt("%.4f", r.vertical_amplitude_m) << " | "
       << fmt("%.4f", p.vertical_amplitude_m) << " | " << fmt("%.4f", f.vertical_amplitude_m) << " | "
       << paper.reduced_amplitude_m << " | " << paper.traditional_amplitude_m << " | "
       << fmt("%.4f", r.integration_s) << " | " << fmt("%.4f", f.integration_s) << " | " << fmt("%.1f", ratio) << " |\n";
    std::fprintf(stderr, "validate: table 2, omega %g: reduced %.4f m, full %.4f m\n",
                 paper.frequency_per_m, r.vertical_amplitude_m, f.vertical_amplitude_m);
  }

  // Convergence of the full model to the reduced one.
  conv_csv << "scenario,road_stiffness_N_per_m,wheel_inertia_scale,road_damping_Ns_per_m,"
              "reduced_amplitude_m,full_amplitude_m,amplitude_relative_difference,max_dy_m,rms_dy_m,"
              "reduced_integration_s,full_integration_s\n";
  md << "\n### Convergence of the full model to the reduced one\n\n"
     << "Road stiffness k up, wheel inertia scale s down (J_w times s in both models, "
        "airborne phase included), damping c = 5e4 sqrt(k s / 1e7) N s/m (one contact damping "
        "ratio). rtol 1e-8. dy: |y_full(t) - y_reduced(t)| over the whole run.\n\n"
     << "| scenario | k (N/m) | s | reduced A (m) | full A (m) | |dA|/A | max dy (mm) | rms dy (mm) |\n"
        "|---|---|---|---|---|---|---|---|\n";
  for (const char* name : {"table2_sine02_30kmh.json", "table2_sine05_30kmh.json", "pit_30kmh.json"}) {
    Scenario base = load(o, (fs::path(o.scenario_dir) / name).string());
    base.solver.rtol = 1e-8;
    base.solver.atol = 1e-10;
    Scenario full_base = base;
    full_base.solver.method = trackride::SolverMethod::kBdf;
    for (const auto& row : trackride::convergence_study(full_base, trackride::default_convergence_ladder())) {
      conv_csv << name << ',' << row.setting.stiffness_N_per_m << ',' << row.setting.inertia_scale << ','
               << row.damping_Ns_per_m << ',' << row.reduced.vertical_amplitude_m << ','
               << row.full.vertical_amplitude_m << ',' << row.amplitude_relative_difference << ','
               << row.height.max_m << ',' << row.height.rms_m << ',' << row.reduced.integration_s << ','
               << row.full.integration_s << '\n';
      md << "| " << name << " | " << fmt("%.0e", row.setting.stiffness_N_per_m) << " | "
         << row.setting.inertia_scale << " | " << fmt("%.4f", row.reduced.vertical_amplitude_m) << " | "
         << fmt("%.4f", row.full.vertical_amplitude_m) << " | "
         << fmt("%.2f %%", 100 * row.amplitude_relative_difference) << " | "
         << fmt("%.2f", 1e3 * row.height.max_m) << " | " << fmt("%.2f", 1e3 * row.height.rms_m) << " |\n";
      std::fprintf(stderr, "validate: convergence %s k %.0e s %g: |dA|/A %.2f %%\n", name,
                   row.setting.stiffness_N_per_m, row.setting.inertia_scale,
                   100 * row.amplitude_relative_difference);
    }
  }

  // The wheel inertia on the road against a near-rigid road in the full model.
  std::ostringstream inertia_csv;
  inertia_csv << "scenario,full_amplitude_m,reduced_paper_amplitude_m,reduced_inertia_amplitude_m,"
                 "full_pitch_rad,reduced_paper_pitch_rad,reduced_inertia_pitch_rad,"
                 "reduced_paper_integration_s,reduced_inertia_integration_s\n";
  md << "\n### The wheel inertia on the road (`reduced.wheel_inertia`)\n\n"
     << "The full model at k = 1e9 N/m (c = 5e5 N s/m) with the printed wheel inertia, against the "
        "reduced model without it (the paper's eq 19, `false`) and with it (`true`, the default). "
        "rtol 1e-8 (reduced: dopri; full: BDF). A: peak-to-peak of y_c, and of the pitch.\n\n"
     << "| scenario | full A (m) | reduced, J_w = 0 | reduced, with J_w | full pitch (rad) | J_w = 0 | with J_w "
        "| time J_w = 0 (s) | time with J_w (s) |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const char* name : {"table2_sine005_30kmh.json", "table2_sine02_30kmh.json", "table2_sine05_30kmh.json",
                           "fig4_sine015_60kmh.json", "pit_30kmh.json"}) {
    Scenario with = load(o, (fs::path(o.scenario_dir) / name).string());
    with.solver.method = trackride::SolverMethod::kDopri;
    with.solver.rtol = 1e-8;
    with.solver.atol = 1e-10;
    with.wheel_inertia_on_road = true;
    Scenario without = with;
    without.wheel_inertia_on_road = false;
    Scenario full = trackride::as_full_model(with);
    full.solver.method = trackride::SolverMethod::kBdf;
    full.road_stiffness_N_per_m = 1e9;
    full.road_damping_Ns_per_m = 5e5;
    const auto f = trackride::run_model(full);
    const auto a = trackride::run_model(without, o.repeats);
    const auto b = trackride::run_model(with, o.repeats);
    auto pct = [&](double v, double ref) { return fmt("%.4f", v) + fmt(" (%+.1f %%)", 100.0 * (v - ref) / ref); };
    inertia_csv << name << ',' << f.vertical_amplitude_m << ',' << a.vertical_amplitude_m << ','
                << b.vertical_amplitude_m << ',' << f.pitch_amplitude_rad << ',' << a.pitch_amplitude_rad << ','
                << b.pitch_amplitude_rad << ',' << a.integration_s << ',' << b.integration_s << '\n';
    md << "| " << name << " | " << fmt("%.4f", f.vertical_amplitude_m) << " | "
       << pct(a.vertical_amplitude_m, f.vertical_amplitude_m) << " | " << pct(b.vertical_amplitude_m, f.vertical_amplitude_m)
       << " | " << fmt("%.4f", f.pitch_amplitude_rad) << " | " << pct(a.pitch_amplitude_rad, f.pitch_amplitude_rad)
       << " | " << pct(b.pitch_amplitude_rad, f.pitch_amplitude_rad) << " | " << fmt("%.4f", a.integration_s)
       << " | " << fmt("%.4f", b.integration_s) << " |\n";
    std::fprintf(stderr, "validate: wheel inertia %s: full %.4f, J_w = 0 %.4f, with J_w %.4f m\n", name,
                 f.vertical_amplitude_m, a.vertical_amplitude_m, b.vertical_amplitude_m);
  }

  // Speed at matched accuracy.
  const std::vector<double> ladder = {1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7};
  const std::vector<trackride::SolverMethod> methods = {
      trackride::SolverMethod::kAuto,  trackride::SolverMethod::kDopri, trackride::SolverMethod::kArk4,
      trackride::SolverMethod::kArk5,  trackride::SolverMethod::kAdams, trackride::SolverMethod::kBdf,
      trackride::SolverMethod::kErk};
  speed_csv << "frequency_per_m,model,method,rtol,amplitude_m,reference_amplitude_m,integration_s,steps\n";
  md << "\n### Speed at matched accuracy\n\n"
     << "Each model with the fastest of auto, dopri, ark4, ark5, Adams, BDF and ERK, each at the loosest rtol (atol = "
        "rtol / 100) from which every tighter rtol keeps its amplitude within 1 % of the model's "
        "own run at rtol 1e-9 (reduced: dopri; full: BDF).\n\n"
     << "| omega (1/m) | reduced method, rtol | reduced time (s) | full method, rtol | full time (s) | "
        "full / reduced |\n|---|---|---|---|---|---|\n";
  for (const auto& paper : trackride::paper_table2()) {
    const Scenario s = load(o, table2_scenario(o.scenario_dir, paper.frequency_per_m));
    const Scenario full = trackride::as_full_model(s);
    const auto r = trackride::matched_accuracy_run(s, methods, ladder, 1e-9, 0.01, o.repeats);
    const auto f = trackride::matched_accuracy_run(full, methods, ladder, 1e-9, 0.01, o.repeats);
    for (const auto* m : {&r, &f})
      speed_csv << paper.frequency_per_m << ',' << (m == &r ? "reduced" : "full") << ','
                << trackride::solver_method_name(m->method) << ',' << m->rtol << ','
                << m->run.vertical_amplitude_m << ',' << m->reference_amplitude_m << ','
                << m->run.integration_s << ',' << m->run.steps << '\n';
    const double ratio = f.run.integration_s / r.run.integration_s;
    md << "| " << paper.frequency_per_m << " | " << trackride::solver_method_name(r.method) << ", "
       << fmt("%.0e", r.rtol) << " | " << fmt("%.4f", r.run.integration_s) << " | "
       << trackride::solver_method_name(f.method) << ", " << fmt("%.0e", f.rtol) << " | "
       << fmt("%.4f", f.run.integration_s) << " | " << fmt("%.1f", ratio) << " |\n";
    std::fprintf(stderr, "validate: matched accuracy, omega %g: full / reduced %.1f\n",
                 paper.frequency_per_m, ratio);
  }
  md << "\n" << kEnd << "\n";

  const fs::path out(o.out_dir);
  trackride::write_text_file((out / "table2.csv").string(), table_csv.str());
  trackride::write_text_file((out / "convergence.csv").string(), conv_csv.str());
  trackride::write_text_file((out / "matched_speed.csv").string(), speed_csv.str());
  trackride::write_text_file((out / "wheel_inertia.csv").string(), inertia_csv.str());
  trackride::write_text_file((out / "validation.md").string(), md.str());
  if (!o.doc_path.empty()) {
    std::ifstream in(o.doc_path);
    std::stringstream doc;
    doc << in.rdbuf();
    std::string text = doc.str();
    const auto b = text.find(kBegin), e = text.find(kEnd);
    if (b == std::string::npos || e == std::string::npos || e < b)
      throw std::runtime_error(o.doc_path + ": no '" + kBegin + "' ... '" + kEnd + "' section to replace");
    text.replace(b, e + std::string(kEnd).size() + 1 - b, md.str());
    trackride::write_text_file(o.doc_path, text);
  }
  std::printf("validation tables -> %s%s%s\n", o.out_dir.c_str(), o.doc_path.empty() ? "" : ", ",
              o.doc_path.c_str());
  return 0;
}

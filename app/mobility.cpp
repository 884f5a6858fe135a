// `trackride mobility VEHICLE.json... --out DIR`: the ride-limited speed on
// RMS-roughness courses (6 W at the driver) and the speed over half-round
// obstacles (2.5 g), as NRMM tabulates them (docs/RIDE.md §4), for one
// vehicle or several in one pool of threads; and `trackride mobility-merge`,
// which joins the shards of one study. The directory's rules are
// trackride/mobility_store.hpp's.
#include "mobility.hpp"

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <thread>

#include "progress.hpp"
#include "trackride/errors.hpp"
#include "trackride/mobility_store.hpp"

namespace {

// "FILE:RATING_IN" (the last ':' splits them) as a measured course.
trackride::MeasuredCourse course_option(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  trackride::MeasuredCourse c;
  char* end = nullptr;
  if (colon != std::string::npos && colon > 0 && colon + 1 < text.size()) {
    c.file = text.substr(0, colon);
    c.rating_in = std::strtod(text.c_str() + colon + 1, &end);
  }
  if (!end || *end != '\0')
    throw trackride::InputError("command line", "--course", "expects FILE:RATING_IN (the rating in inches), got \"" +
                                                                text.substr(0, 80) + "\"");
  return c;
}

}  // namespace

int mobility_command(const MobilityOptions& options) {
  MobilityOptions o = options;
  for (const std::string& text : o.courses) o.settings.measured_courses.push_back(course_option(text));
  if (o.only_courses) {
    if (o.courses.empty()) throw trackride::InputError("command line", "--only-courses", "needs at least one --course");
    o.settings.roughness_rms_in.clear();
    o.settings.obstacle_height_in.clear();
  }
  trackride::MobilitySettings& s = o.settings;
  if (s.jobs <= 0) s.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Every input is read once and checked before the output directory is
  // touched: a bad setting or file leaves an earlier run's results as they
  // were, and what each row is fingerprinted from is what it drives.
  const trackride::MobilityStudy study = trackride::plan_mobility(
      trackride::mobility_vehicle_files(o.vehicle_files), s,
      o.shard.empty() ? trackride::SweepShard{} : trackride::parse_sweep_shard(o.shard));
  trackride::MobilityDirectory dir(study, o.out_dir, o.resume);
  const std::size_t total = dir.total();
  const bool several = study.names.size() > 1;
  std::fprintf(stderr, "mobility %s: %zu courses%s (%zu done before), %d threads\n",
               several ? (std::to_string(study.names.size()) + " vehicles").c_str() : o.vehicle_files[0].c_str(), total,
               study.shard.whole() ? "" : (" of shard " + o.shard).c_str(), dir.done(), s.jobs);
  Progress progress(total, dir.done(), "courses");
  const auto t0 = std::chrono::steady_clock::now();
  trackride::fleet_mobility_tables(
      study.vehicles, s,
      [&](const trackride::MobilityRow& r, const trackride::FleetTask& t) {
        if (!r.ok && s.stop && s.stop->load() != 0) return;  // cut short: not done
        dir.record(t, r);
        const auto [what, how] = trackride::mobility_progress_text(study, t, r);
        progress.update(r.ok, what, how);
      },
      [&](const trackride::FleetTask& t, trackride::MobilityRow& r) { return !study.in_shard(t) || dir.finished(t, r); });
  if (s.stop && s.stop->load() != 0) {
    std::fprintf(stderr, "trackride: mobility interrupted by signal %d: %zu of %zu courses done and kept in %s; "
                 "no table written (rerun with --resume)\n", s.stop->load(), dir.done(), total, o.out_dir.c_str());
    return 128 + s.stop->load();
  }
  const std::vector<std::string> written = dir.finish();
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string files;
  for (const std::string& f : written) files += (files.empty() ? " -> " : ", ") + f;
  if (!study.shard.whole())
    files = " -> " + o.out_dir + " (shard " + o.shard + "; join the shards with trackride mobility-merge)";
  std::printf("%s: %zu courses in %.1f s%s\n", several ? "mobility" : o.vehicle_files[0].c_str(), total, el,
              files.c_str());
  return dir.failed() > 0 ? 1 : 0;
}

int mobility_merge_command(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  const trackride::MobilityMerge m = trackride::merge_mobility_shards(shard_dirs, out_dir);
  std::string files;
  for (const std::string& f : m.written) files += (files.empty() ? " -> " : ", ") + f;
  std::printf("mobility-merge: %d shards, %zu rows (%zu failed)%s\n", m.shards, m.rows, m.failed, files.c_str());
  return m.failed ? 1 : 0;
}

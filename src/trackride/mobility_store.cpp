// A mobility study's directory (see mobility_store.hpp): the rows kept as
// courses end, the tables, the long table of every vehicle, the manifest
// that says what the rows were computed from, and the merge of shards.
#include "trackride/mobility_store.hpp"

#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <map>
#include <stdexcept>
#include <tuple>

#include "trackride/errors.hpp"
#include "trackride/json_input.hpp"
#include "trackride/output.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/version.hpp"

namespace trackride {
namespace {

namespace fs = std::filesystem;

const char* const kManifest = "mobility.manifest.json";
const char* const kLongTable = "mobility.csv";

// A level's part of a file name: its shortest exact text, '.' as 'p', so that
// two levels never share a file (6 and 6.0000001 in once did).
std::string level_name(double level) {
  std::string s = mobility_level_text(level);
  for (char& c : s)
    if (c == '.') c = 'p';
  return s;
}

// A CSV field as the tables write it: quoted, inner quotes doubled, one line.
std::string csv_quoted(const std::string& text) {
  std::string q = "\"";
  for (char c : text) q += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return q + "\"";
}

// Each table: its file and its header.
struct TableKind {
  MobilityTable table;
  const char* file;
  const char* header;
};
const TableKind kTables[] = {
    {MobilityTable::kRoughness, "ride_limited_speed.csv", "roughness_rms_in,speed_6W_kmh,absorbed_power_W,runs,scenario\n"},
    {MobilityTable::kObstacle, "obstacle_speed.csv", "obstacle_height_in,speed_2p5g_kmh,peak_accel_g,runs,scenario\n"},
    {MobilityTable::kMeasured, "measured_course_speed.csv",
     "course,rating_in,profile_rms_in,speed_6W_kmh,absorbed_power_W,runs,scenario\n"},
};

// A row's fields after its level: speed, metric (and its unit, for the long
// table), runs, and its scenario's path (`scenario`) or, failed, its error.
std::string row_fields(const MobilityRow& r, double top_speed_kmh, const std::string& scenario,
                       const std::string& unit = "") {
  char line[1024];
  const std::string after_metric = unit.empty() ? "" : "," + unit;
  if (!r.ok)
    std::snprintf(line, sizeof line, "failed,%s,%d,%s", after_metric.c_str(), r.runs,
                  csv_quoted(r.error.substr(0, 300)).c_str());
  else
    std::snprintf(line, sizeof line, "%s,%.6g%s,%d,%s", mobility_speed_text(r, top_speed_kmh).c_str(), r.metric,
                  after_metric.c_str(), r.runs, scenario.c_str());
  return line;
}

// What a course's row depends on: the program, the vehicle file's contents,
// the search's settings and the course (a measured course's profile as
// driven, so an edited file is run again). A resumed run keeps a row only if
// this is unchanged.
std::string fingerprint(const MobilityInputs& in, const MobilitySettings& s, const MobilityCourse& c) {
  nlohmann::json j = {{"version", version()}, {"vehicle", nlohmann::json::parse(in.vehicle_json)},
                      {"low", s.low_speed_kmh}, {"top", s.top_speed_kmh}, {"step", s.bracket_step_kmh},
                      {"tolerance", s.tolerance_kmh}, {"power", s.power_limit_W}, {"peak", s.peak_limit_g},
                      {"point", s.ride_point}, {"table", static_cast<int>(c.table)}, {"level", c.level}};
  if (c.table == MobilityTable::kRoughness) {
    j["window"] = s.roughness_window_m;
    j["spectrum"] = s.roughness_spectrum;
  }
  // The power's search predicts its crossing (since 2026-12-21): a row the
  // scan and bisection found is not resumed into a table of the new search's.
  if (c.table != MobilityTable::kObstacle) j["search"] = "power law";
  if (c.table == MobilityTable::kMeasured)
    j["course"] = {{"name", c.name}, {"x_m", in.measured.at(c.index).x_m}, {"y_m", in.measured.at(c.index).y_m}};
  return fingerprint_hex(j.dump());
}

void save_row(const fs::path& path, const std::string& print, const MobilityRow& r) {
  const nlohmann::json j = {{"fingerprint", print}, {"level", r.level}, {"ok", r.ok}, {"limited", r.limited},
                            {"at_lowest", r.at_lowest}, {"speed_kmh", r.speed_kmh}, {"metric", r.metric},
                            {"runs", r.runs}, {"scenario", r.scenario_json}, {"error", r.error},
                            {"course", r.course}, {"profile_rms_in", r.profile_rms_in}};
  write_text_file(path.string(), j.dump(1) + "\n");
}

// A row saved by an earlier run of the same course; refuses one of others.
bool load_row(const fs::path& path, const std::string& print, MobilityRow& r) {
  if (!fs::exists(path)) return false;
  const nlohmann::json j = parse_json_file(path.string());
  try {
    if (j.at("fingerprint").get<std::string>() != print)
      throw InputError(path.string(), "fingerprint",
                       "made for another vehicle file, other settings, another course profile or another trackride "
                       "version; remove it or run without --resume");
    r.level = j.at("level").get<double>();
    r.ok = j.at("ok").get<bool>();
    r.limited = j.at("limited").get<bool>();
    r.at_lowest = j.at("at_lowest").get<bool>();
    r.speed_kmh = j.at("speed_kmh").get<double>();
    r.metric = j.at("metric").get<double>();
    r.runs = j.at("runs").get<int>();
    r.scenario_json = j.at("scenario").get<std::string>();
    r.error = j.at("error").get<std::string>();
    r.course = j.at("course").get<std::string>();
    r.profile_rms_in = j.at("profile_rms_in").get<double>();
  } catch (const nlohmann::json::exception&) {
    throw InputError(path.string(), "", "is not a row trackride mobility wrote; remove it or run without --resume");
  }
  return true;
}

std::string shard_text(SweepShard s) { return std::to_string(s.k) + "/" + std::to_string(s.n); }

// What the study computes, as its directory's manifest says it (everything a
// merge needs to write the tables, and nothing of where its files were).
nlohmann::json manifest_json(const MobilityStudy& study) {
  nlohmann::json courses = nlohmann::json::array();
  for (const MobilityCourse& c : study.courses)
    courses.push_back({{"table", mobility_table_name(c.table)}, {"level_in", c.level}, {"name", c.name}});
  nlohmann::json j = {{"trackride_version", version()},
                      {"vehicles", study.names},
                      {"courses", courses},
                      {"top_speed_kmh", study.settings.top_speed_kmh},
                      {"fingerprints", study.fingerprints}};
  if (!study.shard.whole()) j["shard"] = shard_text(study.shard);
  return j;
}

// The study a manifest describes (no inputs: enough to write its tables).
MobilityStudy study_of_manifest(const nlohmann::json& j, const std::string& where) {
  MobilityStudy s;
  s.settings.roughness_rms_in.clear();
  s.settings.obstacle_height_in.clear();
  try {
    s.names = j.at("vehicles").get<std::vector<std::string>>();
    std::size_t counts[3] = {};
    for (const nlohmann::json& c : j.at("courses")) {
      const std::string word = c.at("table").get<std::string>();
      const MobilityTable t = word == "obstacle" ? MobilityTable::kObstacle
                              : word == "measured" ? MobilityTable::kMeasured
                                                   : MobilityTable::kRoughness;
      s.courses.push_back({t, c.at("level_in").get<double>(), c.at("name").get<std::string>(),
                           counts[static_cast<int>(t)]++});
      if (t == MobilityTable::kRoughness) s.settings.roughness_rms_in.push_back(s.courses.back().level);
      if (t == MobilityTable::kObstacle) s.settings.obstacle_height_in.push_back(s.courses.back().level);
      if (t == MobilityTable::kMeasured) s.settings.measured_courses.push_back({c.at("name").get<std::string>(), 0});
    }
    s.settings.top_speed_kmh = j.at("top_speed_kmh").get<double>();
    s.fingerprints = j.at("fingerprints").get<std::vector<std::vector<std::string>>>();
    s.shard = j.contains("shard") ? parse_sweep_shard(j.at("shard").get<std::string>(), "shard") : SweepShard{};
  } catch (const std::exception&) {
    throw InputError(where, "", "unreadable manifest (not one trackride mobility wrote)");
  }
  if (s.fingerprints.size() != s.names.size() || s.names.empty())
    throw InputError(where, "fingerprints", "not one list per vehicle");
  for (const auto& v : s.fingerprints)
    if (v.size() != s.courses.size()) throw InputError(where, "fingerprints", "not one per course");
  return s;
}

}  // namespace

std::vector<MobilityVehicleSource> mobility_vehicle_files(const std::vector<std::string>& files) {
  std::vector<MobilityVehicleSource> out;
  for (const std::string& f : files) out.push_back({measured_course_name(f), f, parse_json_file(f)});
  return out;
}

bool MobilityStudy::in_shard(const FleetTask& t) const {
  return trackride::in_shard(static_cast<int>(task_index(t)), shard);
}

std::vector<FleetTask> MobilityStudy::tasks() const {
  std::vector<FleetTask> out;
  for (std::size_t v = 0; v < names.size(); ++v)
    for (std::size_t c = 0; c < courses.size(); ++c)
      if (const FleetTask t{v, courses[c], c}; in_shard(t)) out.push_back(t);
  return out;
}

MobilityStudy plan_mobility(const std::vector<MobilityVehicleSource>& vehicles, const MobilitySettings& settings,
                            SweepShard shard) {
  if (vehicles.empty()) throw InputError("command line", "vehicle", "give at least one vehicle");
  check_mobility_settings(settings);
  MobilityStudy s;
  s.settings = settings;
  s.shard = shard;
  s.courses = mobility_courses(settings);
  const std::vector<MeasuredProfile> measured = read_measured_courses(settings);
  for (const MobilityVehicleSource& v : vehicles) {
    for (std::size_t k = 0; k < s.names.size(); ++k)
      if (s.names[k] == v.name)
        throw InputError("command line", "vehicle", "two vehicles named " + v.name + " (" + s.wheres[k] + " and " +
                                                        v.where + "): their tables would share a directory");
    s.names.push_back(v.name);
    s.wheres.push_back(v.where);
    s.vehicles.push_back(mobility_inputs(v.vehicle, v.where, settings, measured));
    std::vector<std::string>& prints = s.fingerprints.emplace_back();
    for (const MobilityCourse& c : s.courses) prints.push_back(fingerprint(s.vehicles.back(), settings, c));
  }
  return s;
}

const char* mobility_table_name(MobilityTable t) {
  return t == MobilityTable::kObstacle ? "obstacle" : t == MobilityTable::kMeasured ? "measured" : "roughness";
}

const char* mobility_metric_unit(MobilityTable t) { return t == MobilityTable::kObstacle ? "g" : "W"; }

std::string mobility_course_stem(const MobilityCourse& c) {
  switch (c.table) {
    case MobilityTable::kRoughness: return "roughness_" + level_name(c.level) + "in";
    case MobilityTable::kObstacle: return "obstacle_" + level_name(c.level) + "in";
    case MobilityTable::kMeasured: return "course_" + c.name;
  }
  return "";
}

std::string mobility_speed_text(const MobilityRow& r, double top_speed_kmh) {
  char speed[64];
  if (!r.ok)
    return "failed";
  else if (r.at_lowest)
    std::snprintf(speed, sizeof speed, "at most %g", r.speed_kmh);
  else if (r.limited)
    std::snprintf(speed, sizeof speed, "%.2f", r.speed_kmh);
  else
    std::snprintf(speed, sizeof speed, "above %g", top_speed_kmh);
  return speed;
}

std::pair<std::string, std::string> mobility_progress_text(const MobilityStudy& study, const FleetTask& t,
                                                           const MobilityRow& r) {
  const MobilityCourse& c = t.course;
  const MobilitySettings& s = study.settings;
  char what[192], how[64];
  const std::string who = study.names.size() > 1 ? study.names[t.vehicle] + ": " : "";
  if (c.table == MobilityTable::kMeasured)
    std::snprintf(what, sizeof what, "%scourse %s (%g in)", who.c_str(), c.name.c_str(), r.level);
  else
    std::snprintf(what, sizeof what, "%s%s %g in", who.c_str(),
                  c.table == MobilityTable::kObstacle ? "half-round" : "roughness", r.level);
  std::snprintf(how, sizeof how, "%s after %d runs:", r.ok ? "ok" : "FAILED", r.runs);
  std::string result = !r.ok ? r.error
                       : r.limited ? std::to_string(r.speed_kmh) + " km/h"
                                   : "not limited below the top speed";
  const bool peak = c.table == MobilityTable::kObstacle;
  result += jump_note(r, peak ? s.peak_limit_g : s.power_limit_W, peak ? "g" : "W");
  return {what, how + (" " + result)};
}

struct MobilityDirectory::Impl {
  const MobilityStudy& study;
  fs::path dir;
  DirectoryLock lock;
  std::vector<FleetTask> tasks;         // the shard's
  std::vector<MobilityTables> tables;   // every vehicle's rows, those kept and those recorded
  std::vector<char> has_row;            // by task index

  Impl(const MobilityStudy& s, const std::string& d)
      : study(s), dir(d), lock(d), tasks(s.tasks()), tables(s.names.size(), MobilityTables::sized(s.settings)),
        has_row(s.names.size() * s.courses.size(), 0) {}
  // One vehicle's files are in DIR itself, several vehicles' in DIR/<name>.
  fs::path vehicle_dir(std::size_t v) const { return study.names.size() == 1 ? dir : dir / study.names[v]; }
  std::string relative(std::size_t v) const { return study.names.size() == 1 ? "" : study.names[v] + "/"; }
  fs::path row_file(const FleetTask& t) const {
    return vehicle_dir(t.vehicle) / "rows" / (mobility_course_stem(t.course) + ".json");
  }
  const std::string& print(const FleetTask& t) const { return study.fingerprints[t.vehicle][t.slot]; }
  void keep(const FleetTask& t, const MobilityRow& r) {
    tables[t.vehicle].row(t.course) = r;
    has_row[study.task_index(t)] = 1;
  }
};

MobilityDirectory::MobilityDirectory(const MobilityStudy& study, const std::string& dir, bool resume)
    : impl_(std::make_unique<Impl>(study, dir)) {
  Impl& m = *impl_;
  // The rows done before, checked first, so that a resume refused for another
  // vehicle, other settings or an edited course leaves the tables where they are.
  if (resume)
    for (const FleetTask& t : m.tasks) {
      MobilityRow r;
      if (load_row(m.row_file(t), m.print(t), r)) m.keep(t, r);
    }
  // Each finished course is kept in rows/ as it ends, so that --resume runs
  // only the rest; a run without --resume starts afresh. The tables are
  // written when every course is done: until then none is left from before.
  try {
    fs::create_directories(m.dir);
    fs::remove(m.dir / kLongTable);
    for (std::size_t v = 0; v < study.names.size(); ++v) {
      const fs::path d = m.vehicle_dir(v);
      for (const TableKind& k : kTables) fs::remove(d / k.file);
      if (!resume) {
        fs::remove_all(d / "rows");
        fs::remove_all(d / "scenarios");
      }
      fs::create_directories(d / "scenarios");
      fs::create_directories(d / "rows");
    }
  } catch (const fs::filesystem_error& e) {
    throw InputError(e.path1().string(), "", std::string("cannot prepare the output directory (") +
                                                 e.code().message() + ")");
  }
  write_text_file((m.dir / kManifest).string(), manifest_json(study).dump(1) + "\n");
}

MobilityDirectory::~MobilityDirectory() = default;

bool MobilityDirectory::finished(const FleetTask& t, MobilityRow& row) const {
  if (!impl_->has_row[impl_->study.task_index(t)]) return false;
  row = impl_->tables[t.vehicle].row(t.course);
  return true;
}

void MobilityDirectory::record(const FleetTask& t, const MobilityRow& row) {
  save_row(impl_->row_file(t), impl_->print(t), row);
  impl_->keep(t, row);
}

std::size_t MobilityDirectory::done() const {
  return static_cast<std::size_t>(std::count(impl_->has_row.begin(), impl_->has_row.end(), 1));
}

std::size_t MobilityDirectory::failed() const {
  std::size_t n = 0;
  for (const FleetTask& t : impl_->tasks)
    n += impl_->has_row[impl_->study.task_index(t)] && !impl_->tables[t.vehicle].row(t.course).ok;
  return n;
}

std::size_t MobilityDirectory::total() const { return impl_->tasks.size(); }

std::vector<std::string> MobilityDirectory::finish() {
  const Impl& m = *impl_;
  const MobilityStudy& study = m.study;
  if (!study.shard.whole()) return {};
  if (done() != total()) throw std::logic_error("MobilityDirectory::finish: a task has no row");
  const std::vector<MobilityTables>& tables = m.tables;
  std::vector<std::string> written;
  const double top = study.settings.top_speed_kmh;
  std::string all = "vehicle,table,course,level_in,speed_kmh,metric,unit,runs,scenario\n";
  for (std::size_t v = 0; v < tables.size(); ++v)
    for (const TableKind& k : kTables) {
      const std::vector<MobilityRow>& rows = tables[v].of(k.table);
      if (rows.empty()) continue;
      std::string out = k.header;
      for (const MobilityRow& r : rows) {
        const std::string stem = mobility_course_stem({k.table, r.level, r.course});
        const std::string scenario = "scenarios/" + stem + ".json";
        if (r.ok) write_text_file((m.vehicle_dir(v) / scenario).string(), r.scenario_json);
        std::string level = mobility_level_text(r.level);
        if (k.table == MobilityTable::kMeasured) {
          char rms[32];
          std::snprintf(rms, sizeof rms, "%.4g", r.profile_rms_in);
          level = r.course + "," + level + "," + rms;
        }
        out += level + "," + row_fields(r, top, scenario) + "\n";
        all += study.names[v] + "," + mobility_table_name(k.table) + "," + stem + "," + mobility_level_text(r.level) + "," +
               row_fields(r, top, m.relative(v) + scenario, mobility_metric_unit(k.table)) + "\n";
      }
      write_text_file((m.vehicle_dir(v) / k.file).string(), out);
      written.push_back((m.vehicle_dir(v) / k.file).string());
    }
  write_text_file((m.dir / kLongTable).string(), all);
  written.push_back((m.dir / kLongTable).string());
  return written;
}

MobilityMerge merge_mobility_shards(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  if (shard_dirs.empty()) throw InputError("command line", "mobility-merge", "give the shards' directories");
  struct Shard {
    std::string dir;
    nlohmann::json manifest;
    MobilityStudy study;
  };
  std::vector<Shard> shards;
  std::map<int, std::string> seen;
  for (const std::string& dir : shard_dirs) {
    const fs::path file = fs::path(dir) / kManifest;
    if (!fs::exists(file)) throw InputError(dir, "", std::string("not a mobility directory (no ") + kManifest + ")");
    Shard s{dir, parse_json_file(file.string()), {}};
    s.study = study_of_manifest(s.manifest, file.string());
    std::error_code ec;
    if (fs::equivalent(dir, out_dir, ec))
      throw InputError(dir, "", "is the merge's output directory too: merge into another one");
    if (!shards.empty()) {
      nlohmann::json a = shards.front().manifest, b = s.manifest;
      a.erase("shard");
      b.erase("shard");
      if (a != b) throw InputError(dir, "", "a shard of a different study from " + shards.front().dir + "'s");
      if (s.study.shard.n != shards.front().study.shard.n)
        throw InputError(dir, "", "is shard " + shard_text(s.study.shard) + ", " + shards.front().dir + " shard " +
                                      shard_text(shards.front().study.shard));
    }
    if (const auto it = seen.find(s.study.shard.k); it != seen.end())
      throw InputError(dir, "", "is shard " + shard_text(s.study.shard) + " again (" + it->second + " is too)");
    seen[s.study.shard.k] = dir;
    shards.push_back(std::move(s));
  }
  MobilityStudy whole = shards.front().study;
  whole.shard = {};
  // Each row from the shard that holds it, its fingerprint checked.
  std::size_t missing = 0;
  std::string first_missing;
  std::vector<std::tuple<FleetTask, MobilityRow>> rows;
  for (const FleetTask& t : whole.tasks()) {
    const int k = static_cast<int>(whole.task_index(t) % static_cast<std::size_t>(shards.front().study.shard.n)) + 1;
    const auto it = seen.find(k);
    const fs::path dir = it == seen.end() ? fs::path() : fs::path(it->second);
    const fs::path file = (whole.names.size() == 1 ? dir : dir / whole.names[t.vehicle]) / "rows" /
                          (mobility_course_stem(t.course) + ".json");
    MobilityRow r;
    if (it == seen.end() || !load_row(file, whole.fingerprints[t.vehicle][t.slot], r)) {
      if (missing++ == 0)
        first_missing = whole.names[t.vehicle] + " " + mobility_course_stem(t.course) + " (shard " +
                        std::to_string(k) + "/" + std::to_string(shards.front().study.shard.n) +
                        (it == seen.end() ? ", not given)" : ", unfinished)");
      continue;
    }
    rows.emplace_back(t, r);
  }
  if (missing)
    throw InputError("command line", "mobility-merge", std::to_string(missing) + " rows are missing, the first " +
                                                           first_missing);
  MobilityDirectory out(whole, out_dir, false);
  for (const auto& [t, r] : rows) out.record(t, r);
  MobilityMerge merged;
  merged.shards = static_cast<int>(shards.size());
  merged.rows = rows.size();
  merged.failed = out.failed();
  merged.written = out.finish();
  return merged;
}

}  // namespace trackride

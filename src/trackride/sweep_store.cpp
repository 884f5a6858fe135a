// A sweep's directory (see sweep_store.hpp): the manifest that says what the
// rows were computed from, the partial table that survives an interruption,
// the final table, and the merge of shards.
#include "trackride/sweep_store.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <stdexcept>

#include "trackride/errors.hpp"
#include "trackride/json_input.hpp"
#include "trackride/output.hpp"
#include "trackride/sweep_table.hpp"
#include "trackride/version.hpp"

namespace trackride {
namespace {

namespace fs = std::filesystem;

std::string shard_text(SweepShard s) { return std::to_string(s.k) + "/" + std::to_string(s.n); }

nlohmann::json manifest_json(const SweepPlan& plan) {
  nlohmann::json j = {{"trackride_version", version()},
                      {"keys", plan.keys},
                      {"base", nlohmann::json::parse(plan.scenario.expanded_text(plan.sets, {}))}};
  nlohmann::json& list = j["cases"] = nlohmann::json::array();
  for (std::size_t k = 0; k < plan.cases.size(); ++k) {
    nlohmann::json values = nlohmann::json::array();
    for (const auto& v : plan.cases[k].values) values.push_back(nlohmann::json::parse(v));
    list.push_back({{"case", plan.cases[k].index}, {"values", values}, {"fingerprint", plan.fingerprints[k]}});
  }
  if (!plan.shard.whole()) j["shard"] = shard_text(plan.shard);
  return j;
}

// What makes manifest `now` another sweep than `old`, or "" when it is the
// same sweep as far as the cases in `check` go (every case when null).
std::string manifest_difference(const nlohmann::json& old, const nlohmann::json& now, const std::vector<int>* check) {
  if (!old.is_object() || !old.contains("cases") || !old["cases"].is_array()) return "unreadable manifest";
  if (old.value("trackride_version", "") != now["trackride_version"])
    return "trackride " + old.value("trackride_version", std::string("?")) + ", this is " +
           now["trackride_version"].get<std::string>();
  if (old.value("keys", nlohmann::json()) != now["keys"])
    return "swept keys " + old.value("keys", nlohmann::json()).dump() + ", now " + now["keys"].dump();
  if (old.value("base", nlohmann::json()) != now["base"]) {
    std::string where;
    const nlohmann::json patch = nlohmann::json::diff(old.value("base", nlohmann::json()), now["base"]);
    for (std::size_t k = 0; k < patch.size() && k < 3; ++k) where += (k ? ", " : "") + patch[k]["path"].get<std::string>();
    return "the scenario differs at " + where + " (the file, the vehicle, a --set)";
  }
  if (old["cases"].size() != now["cases"].size())
    return std::to_string(old["cases"].size()) + " cases, now " + std::to_string(now["cases"].size());
  auto case_difference = [&](std::size_t index) -> std::string {
    const nlohmann::json& a = old["cases"][index];
    const nlohmann::json& b = now["cases"][index];
    if (!a.is_object() || a.value("values", nlohmann::json()) != b["values"])
      return "case " + std::to_string(index) + " had values " + a.value("values", nlohmann::json()).dump() +
             ", now " + b["values"].dump();
    if (a.value("fingerprint", nlohmann::json()) != b["fingerprint"])
      return "case " + std::to_string(index) + " reads a file whose contents changed";
    return "";
  };
  if (check) {
    for (int index : *check)
      if (std::string d = case_difference(static_cast<std::size_t>(index)); !d.empty()) return d;
  } else {
    for (std::size_t index = 0; index < now["cases"].size(); ++index)
      if (std::string d = case_difference(index); !d.empty()) return d;
  }
  const std::string old_shard = old.value("shard", std::string("1/1")), new_shard = now.value("shard", std::string("1/1"));
  if (old_shard != new_shard) return "shard " + old_shard + ", now " + new_shard;
  return "";
}

// A manifest read back, its shape checked before anything is taken from it
// (found by a hostile user: a tampered shard manifest gave sweep-merge a raw
// JSON type error naming no file).
nlohmann::json read_manifest(const fs::path& path) {
  nlohmann::json j = parse_json_file(path.string());
  auto refuse = [&](const std::string& key, const std::string& problem) {
    throw InputError(path.string(), key, problem + " (not a manifest trackride wrote)");
  };
  if (!j.is_object()) refuse("", "is not a JSON object");
  if (!j.contains("trackride_version") || !j["trackride_version"].is_string()) refuse("trackride_version", "must be a string");
  if (!j.contains("keys") || !j["keys"].is_array() || j["keys"].empty()) refuse("keys", "must be a list of keys");
  for (const auto& k : j["keys"])
    if (!k.is_string()) refuse("keys", "must be strings");
  if (!j.contains("base") || !j["base"].is_object()) refuse("base", "must be an object");
  if (!j.contains("cases") || !j["cases"].is_array() || j["cases"].empty()) refuse("cases", "must be a list of cases");
  for (std::size_t k = 0; k < j["cases"].size(); ++k) {
    const nlohmann::json& c = j["cases"][k];
    const std::string where = "cases[" + std::to_string(k) + "]";
    if (!c.is_object() || !c.contains("values") || !c["values"].is_array() ||
        c["values"].size() != j["keys"].size())
      refuse(where, "must hold one value per key");
    if (!c.contains("fingerprint") || !c["fingerprint"].is_string()) refuse(where + ".fingerprint", "must be a string");
  }
  if (j.contains("shard") && !j["shard"].is_string()) refuse("shard", "must be a string K/N");
  return j;
}

// The shard a manifest records (1/1 for a whole sweep).
SweepShard manifest_shard(const nlohmann::json& manifest, const fs::path& path) {
  const std::string text = manifest.value("shard", std::string("1/1"));
  try {
    return parse_sweep_shard(text);
  } catch (const InputError&) {
    throw InputError(path.string(), "shard", "'" + text.substr(0, 32) + "' is not K/N (not a manifest trackride wrote)");
  }
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

}  // namespace

SweepShard parse_sweep_shard(const std::string& text, const std::string& where) {
  auto refuse = [&](const std::string& problem) {
    throw InputError("command line", where, "'" + text.substr(0, 32) + "': " + problem);
  };
  const std::size_t slash = text.find('/');
  auto number = [&](const std::string& part) {
    if (part.empty() || part.size() > 7 || part.find_first_not_of("0123456789") != std::string::npos)
      refuse("must be K/N with whole numbers, e.g. 3/8");
    return std::stoi(part);
  };
  if (slash == std::string::npos) refuse("must be K/N, e.g. 3/8 (the third of eight shares)");
  SweepShard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (s.n < 1 || s.n > 1000000) refuse("N must be from 1 to 1000000");
  if (s.k < 1 || s.k > s.n) refuse("K must be from 1 to N");
  return s;
}

std::vector<SweepCase> SweepPlan::shard_cases() const {
  std::vector<SweepCase> out;
  for (const SweepCase& c : cases)
    if (in_shard(c.index, shard)) out.push_back(c);
  return out;
}

std::string SweepPlan::header() const { return sweep_table_header(keys); }

SweepPlan plan_sweep(const SweepScenario& scenario, const std::vector<std::string>& sets, SweepShard shard) {
  SweepPlan plan{scenario, sets, {}, {}, {}, shard};
  const std::vector<SweepAxis> axes = scenario.axes();
  if (axes.empty()) throw InputError(scenario.name(), "sweep", "missing: nothing to sweep");
  for (const SweepAxis& a : axes) plan.keys.push_back(a.key);
  plan.cases = expand_sweep(axes);
  scenario.load(sets, plan.cases[0].overrides);  // throws the input error of a sweep that cannot start
  for (const SweepCase& c : plan.cases) plan.fingerprints.push_back(scenario.fingerprint(sets, c.overrides));
  return plan;
}

struct SweepDirectory::Impl {
  const SweepPlan& plan;
  DirectoryLock lock;
  std::string table, partial;
  std::map<int, std::string> rows;
  std::map<int, std::string> row_file;  // the table each resumed row came from
  std::vector<SweepCase> todo;
  std::size_t total = 0;
  std::FILE* log = nullptr;

  Impl(const SweepPlan& p, const std::string& dir) : plan(p), lock(dir) {}
  ~Impl() {
    if (log) std::fclose(log);
  }

  // The rows of an earlier run's table (none if the file is missing).
  void keep_rows_of(const fs::path& file, const std::vector<SweepCase>& cases) {
    if (!fs::exists(file)) return;
    // Fingerprints are checked once the manifest has been (it says what differs).
    SweepTableRows t = read_sweep_table(read_text(file), file.string(), plan.header(), cases, {});
    if (t.cut_line != 0)
      std::fprintf(stderr, "trackride: %s: line %zu was cut short; that case runs again\n", file.string().c_str(),
                   t.cut_line);
    for (auto& [k, line] : t.rows) {
      rows[k] = std::move(line);
      row_file[k] = file.string();
    }
  }
};

SweepDirectory::SweepDirectory(const SweepPlan& plan, const std::string& dir, bool resume)
    : impl_(std::make_unique<Impl>(plan, dir)) {
  Impl& d = *impl_;
  const fs::path root(dir), manifest_path = root / "sweep.manifest.json";
  d.table = (root / "sweep.csv").string();
  d.partial = (root / "sweep.partial.csv").string();
  const nlohmann::json manifest = manifest_json(plan);
  // A fresh sweep drops an earlier one's table first, so that nothing of it
  // is left beside the new manifest (rows are checked by fingerprint too).
  if (!resume) fs::remove(d.table);
  if (resume) {
    d.keep_rows_of(d.table, plan.cases);
    d.keep_rows_of(d.partial, plan.cases);
    if (!d.rows.empty()) {
      if (!fs::exists(manifest_path))
        throw InputError(manifest_path.string(), "", "missing, so the finished rows cannot be checked "
                                                     "against this sweep; remove the tables or run without --resume");
      std::vector<int> finished;
      for (const auto& [k, line] : d.rows) finished.push_back(k);
      const std::string why = manifest_difference(read_manifest(manifest_path), manifest, &finished);
      if (!why.empty())
        throw InputError(manifest_path.string(), "", "made by a different sweep: " + why +
                                                         "; remove the directory's tables or run without --resume");
      for (const auto& [k, line] : d.rows) {
        if (!in_shard(k, plan.shard))
          throw InputError(d.table, "", "holds case " + std::to_string(k) + ", which is not in shard " +
                                            shard_text(plan.shard) + "; remove the tables or run without --resume");
        // A row is the sweep's only if it was computed from what this sweep's
        // case computes, whatever manifest lies beside it.
        const std::string made = sweep_table_fields(line).back();
        if (made != plan.fingerprints[static_cast<std::size_t>(k)])
          throw InputError(d.row_file[k], "", "case " + std::to_string(k) + " was computed by another sweep "
                           "(fingerprint " + made.substr(0, 20) + ", this sweep's " +
                           plan.fingerprints[static_cast<std::size_t>(k)] + "); remove the tables or run without --resume");
      }
    }
  }
  write_text_file(manifest_path.string(), manifest.dump(1) + "\n");
  for (const SweepCase& c : plan.shard_cases()) {
    ++d.total;
    if (!d.rows.count(c.index)) d.todo.push_back(c);
  }
  // The partial table holds every finished row, the resumed ones first.
  std::string text = plan.header() + "\n";
  for (const auto& [k, line] : d.rows) text += line + "\n";
  write_text_file(d.partial, text);
  d.log = std::fopen(d.partial.c_str(), "a");
  if (!d.log) throw std::runtime_error(d.partial + ": cannot append");
}

SweepDirectory::~SweepDirectory() = default;

const std::vector<SweepCase>& SweepDirectory::todo() const { return impl_->todo; }
std::size_t SweepDirectory::done() const { return impl_->rows.size(); }
std::size_t SweepDirectory::total() const { return impl_->total; }
const std::string& SweepDirectory::table_path() const { return impl_->table; }
const std::string& SweepDirectory::partial_path() const { return impl_->partial; }

void SweepDirectory::record(int index, const std::string& row) {
  Impl& d = *impl_;
  if (index < 0 || static_cast<std::size_t>(index) >= d.plan.cases.size() || !in_shard(index, d.plan.shard))
    throw std::logic_error("sweep: case " + std::to_string(index) + " is not in this sweep's shard");
  if (!d.rows.emplace(index, row).second)
    throw std::logic_error("sweep: case " + std::to_string(index) + " was recorded twice");
  if (std::fprintf(d.log, "%s\n", row.c_str()) < 0 || std::fflush(d.log) != 0)
    throw std::runtime_error(d.partial + ": cannot append");
}

std::size_t SweepDirectory::finish() {
  Impl& d = *impl_;
  if (d.rows.size() != d.total)
    throw std::logic_error("sweep: " + std::to_string(d.total - d.rows.size()) + " cases have no row");
  std::string text = d.plan.header() + "\n";
  std::size_t failed = 0;
  for (const auto& [k, line] : d.rows) {
    text += line + "\n";
    failed += line.find(",failed,") != std::string::npos;
  }
  write_text_file(d.table, text);
  std::fclose(d.log);
  d.log = nullptr;
  fs::remove(d.partial);
  return failed;
}

SweepMerge merge_sweep_shards(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  if (shard_dirs.empty()) throw InputError("command line", "sweep-merge", "give the shards' directories");
  struct Shard {
    std::string dir;
    nlohmann::json manifest;
    SweepShard shard;
  };
  std::vector<Shard> shards;
  for (const std::string& dir : shard_dirs) {
    const fs::path manifest_path = fs::path(dir) / "sweep.manifest.json";
    if (!fs::exists(manifest_path))
      throw InputError(dir, "", "not a sweep directory (no sweep.manifest.json)");
    Shard s{dir, read_manifest(manifest_path), {}};
    s.shard = manifest_shard(s.manifest, manifest_path);
    shards.push_back(std::move(s));
  }
  const Shard& first = shards.front();
  std::map<int, std::string> holder;  // shard k -> its directory
  for (const Shard& s : shards) {
    nlohmann::json a = first.manifest, b = s.manifest;
    a.erase("shard");
    b.erase("shard");
    if (const std::string why = manifest_difference(a, b, nullptr); !why.empty())
      throw InputError(s.dir, "", "a shard of a different sweep from " + first.dir + "'s: " + why);
    if (s.shard.n != first.shard.n)
      throw InputError(s.dir, "", "is shard " + shard_text(s.shard) + ", " + first.dir + " shard " +
                                      shard_text(first.shard) + ": the shards of one split have the same N");
    if (const auto [it, fresh] = holder.emplace(s.shard.k, s.dir); !fresh)
      throw InputError(s.dir, "", "is shard " + shard_text(s.shard) + " again (" + it->second +
                                      " holds it): its cases would be duplicated");
  }
  // The cases as the manifest lists them (values as JSON text, like SweepCase's).
  const nlohmann::json& list = first.manifest["cases"];
  std::vector<SweepCase> cases;
  std::vector<std::string> fingerprints;
  for (std::size_t k = 0; k < list.size(); ++k) {
    SweepCase c;
    c.index = static_cast<int>(k);
    for (const auto& v : list[k].value("values", nlohmann::json::array())) c.values.push_back(v.dump());
    cases.push_back(std::move(c));
    fingerprints.push_back(list[k].value("fingerprint", std::string()));
  }
  std::vector<std::string> keys = first.manifest.value("keys", std::vector<std::string>());
  if (cases.empty() || keys.empty() || cases.front().values.size() != keys.size())
    throw InputError(first.dir, "sweep.manifest.json", "unreadable manifest");
  const std::string header = sweep_table_header(keys);
  std::map<int, std::string> rows;
  std::map<int, std::string> row_dir;
  for (const Shard& s : shards) {
    const fs::path table = fs::path(s.dir) / "sweep.csv";
    if (!fs::exists(table))
      throw InputError(s.dir, "", "shard " + shard_text(s.shard) + " is unfinished (no sweep.csv" +
                                      (fs::exists(fs::path(s.dir) / "sweep.partial.csv") ? ", only sweep.partial.csv" : "") +
                                      "): finish it with trackride sweep ... --shard " + shard_text(s.shard) + " --resume");
    const SweepTableRows t = read_sweep_table(read_text(table), table.string(), header, cases, fingerprints,
                                              "rerun the shard");
    if (t.cut_line != 0)
      throw InputError(table.string(), "line " + std::to_string(t.cut_line), "cut short; rerun the shard");
    for (const auto& [k, line] : t.rows) {
      if (!in_shard(k, s.shard))
        throw InputError(table.string(), "", "holds case " + std::to_string(k) + ", which is not in shard " +
                                                 shard_text(s.shard));
      if (const auto [it, fresh] = row_dir.emplace(k, s.dir); !fresh)
        throw InputError(s.dir, "", "case " + std::to_string(k) + " is also in " + it->second);
      rows[k] = line;
    }
  }
  if (rows.size() != cases.size()) {
    std::string missing;
    std::size_t count = 0;
    for (const SweepCase& c : cases) {
      if (rows.count(c.index)) continue;
      if (++count <= 8) {
        const SweepShard of{c.index % first.shard.n + 1, first.shard.n};
        missing += (count > 1 ? ", " : "") + std::to_string(c.index) + " (shard " + shard_text(of) +
                   (holder.count(of.k) ? ", whose table lacks it)" : ", not given)");
      }
    }
    throw InputError("command line", "sweep-merge", std::to_string(count) + " of " + std::to_string(cases.size()) +
                                                       " cases are missing: " + missing + (count > 8 ? ", ..." : ""));
  }
  const DirectoryLock lock(out_dir);
  nlohmann::json manifest = first.manifest;
  manifest.erase("shard");
  SweepMerge result{rows.size(), 0, static_cast<int>(shards.size())};
  std::string text = header + "\n";
  for (const auto& [k, line] : rows) {
    text += line + "\n";
    result.failed += line.find(",failed,") != std::string::npos;
  }
  // The table and its manifest belong together: both or neither.
  OutputSet files;
  std::FILE* table = files.open((fs::path(out_dir) / "sweep.csv").string());
  std::FILE* manifest_file = files.open((fs::path(out_dir) / "sweep.manifest.json").string());
  std::fputs(text.c_str(), table);
  std::fputs((manifest.dump(1) + "\n").c_str(), manifest_file);
  files.commit();
  return result;
}

}  // namespace trackride

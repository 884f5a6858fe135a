// `trackride ride-metrics SIGNAL.csv --out METRICS.json`: the ride metrics of
// a measured (or simulated) acceleration signal, uniformly sampled, with the
// same filters and definitions as a run's summary (docs/RIDE.md).
#include "ride_metrics.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "trackride/errors.hpp"
#include "trackride/output.hpp"
#include "trackride/ride.hpp"
#include "trackride/summary_json.hpp"

namespace {

struct Signal {
  std::vector<double> t, az, ax;
  std::vector<std::size_t> line;  ///< each sample's line in the file
  bool has_ax = false;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == ',') out.emplace_back();
    else if (c != '\r') out.back() += c;
  }
  return out;
}

struct Interrupted {
  int signal;
};

// The rows of the columns named (the first `required` of them must be in
// the header, the rest may be), each a finite number, with their lines.
struct Table {
  std::vector<std::vector<double>> columns;
  std::vector<bool> present;
  std::vector<std::size_t> line;
};

Table read_columns(const std::string& path, const std::vector<std::string>& names, std::size_t required,
                   const std::string& header_hint, const std::atomic<int>* stop) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw trackride::InputError(path, "", "cannot open file");
  std::string line;
  std::size_t line_no = 0;
  auto fail = [&](const std::string& problem) {
    throw trackride::InputError(path, "line " + std::to_string(line_no), problem);
  };
  // The header: the first line that is not a comment.
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_no;
    // A spreadsheet's UTF-8 byte-order mark before the header is not part of it.
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    if (!line.empty() && line[0] != '#') {
      header = split(line);
      break;
    }
  }
  Table t;
  std::vector<long> index;
  for (std::size_t k = 0; k < names.size(); ++k) {
    long c = -1;
    for (std::size_t h = 0; h < header.size(); ++h)
      if (header[h] == names[k]) c = static_cast<long>(h);
    if (c < 0 && k < required) fail("the header needs columns " + header_hint);
    index.push_back(c);
    t.present.push_back(c >= 0);
  }
  t.columns.resize(names.size());
  while (std::getline(in, line)) {
    ++line_no;
    if (stop && line_no % 65536 == 0 && stop->load() != 0) throw Interrupted{stop->load()};
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split(line);
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (index[k] < 0) {
        t.columns[k].push_back(0.0);
        continue;
      }
      if (index[k] >= static_cast<long>(f.size())) fail("has no " + names[k]);
      const std::string& text = f[static_cast<std::size_t>(index[k])];
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !std::isfinite(v)) fail(names[k] + " '" + text.substr(0, 24) + "' is not a finite number");
      t.columns[k].push_back(v);
    }
    t.line.push_back(line_no);
  }
  return t;
}

// The point's column `name` (acceleration or jump): `name`, or <point>_name.
std::string point_column(const RideMetricsOptions& o, const std::string& name) {
  return o.point.empty() ? name : o.point + "_" + name;
}

Signal read_signal(const RideMetricsOptions& o) {
  const std::string az = point_column(o, "az_mps2"), ax = point_column(o, "ax_mps2");
  Table t = read_columns(o.signal_file, {"t_s", az, ax}, 2,
                         "t_s and " + az + (o.point.empty() ? " (and optionally ax_mps2)" : ""), o.stop);
  Signal s;
  s.t = std::move(t.columns[0]);
  s.az = std::move(t.columns[1]);
  s.ax = std::move(t.columns[2]);
  s.has_ax = t.present[2];
  s.line = std::move(t.line);
  if (const auto p = trackride::ride_signal_problem(s.t)) {
    if (p->sample == trackride::RideSignalProblem::kWholeSignal) throw trackride::InputError(o.signal_file, "t_s", p->problem);
    throw trackride::InputError(o.signal_file, "line " + std::to_string(s.line[p->sample]), p->problem);
  }
  return s;
}

// The impulses of --impacts, each within the signal and in time order.
std::vector<trackride::RideImpulse> read_impulses(const RideMetricsOptions& o, const Signal& s) {
  std::vector<trackride::RideImpulse> impulses;
  if (o.impacts_file.empty()) return impulses;
  const std::string dvz = point_column(o, "dvz_mps"), dvx = point_column(o, "dvx_mps");
  const Table t = read_columns(o.impacts_file, {"t_s", dvz, dvx}, 2,
                               "t_s and " + dvz + (o.point.empty() ? " (and optionally dvx_mps)" : ""), o.stop);
  for (std::size_t k = 0; k < t.line.size(); ++k) {
    const auto where = "line " + std::to_string(t.line[k]);
    if (t.columns[0][k] < s.t.front() || t.columns[0][k] > s.t.back())
      throw trackride::InputError(o.impacts_file, where, "t_s lies outside the signal's " + std::to_string(s.t.front()) +
                                                             " to " + std::to_string(s.t.back()) + " s");
    if (k > 0 && t.columns[0][k] < t.columns[0][k - 1])
      throw trackride::InputError(o.impacts_file, where, "t_s comes before the line above it");
    impulses.push_back({t.columns[0][k], t.columns[1][k], s.has_ax ? t.columns[2][k] : 0.0});
  }
  return impulses;
}

}  // namespace

int ride_metrics_command(const RideMetricsOptions& o) {
  Signal s;
  std::vector<trackride::RideImpulse> impulses;
  try {
    s = read_signal(o);
    impulses = read_impulses(o, s);
  } catch (const Interrupted& i) {
    std::fprintf(stderr, "trackride: ride-metrics interrupted; %s not written\n", o.out_file.c_str());
    return 128 + i.signal;
  }
  const double rate = static_cast<double>(s.t.size() - 1) / (s.t.back() - s.t.front());
  const std::vector<double> no_ax;
  trackride::RideMetrics metrics;
  try {
    metrics = trackride::ride_metrics(s.t, s.az, s.has_ax ? s.ax : no_ax, o.settle_s, impulses);
  } catch (const std::invalid_argument& e) {  // too short for the settling, or values the filters overflow on
    throw trackride::InputError(o.signal_file, "--settle-s", e.what());
  }
  nlohmann::json j = trackride::ride_metrics_to_json(metrics);
  if (!s.has_ax) j.erase("longitudinal");
  trackride::write_text_file(o.out_file, j.dump(2) + "\n");
  std::printf("%s: %zu samples at %.6g Hz: a_w %.4g m/s^2, absorbed power %.4g W, peak %.4g g -> %s\n",
              o.signal_file.c_str(), s.t.size(), rate, j["vertical"]["aw_rms_mps2"].get<double>(),
              j["vertical"]["absorbed_power_W"].get<double>(), j["vertical"]["peak_accel_g"].get<double>(),
              o.out_file.c_str());
  return 0;
}

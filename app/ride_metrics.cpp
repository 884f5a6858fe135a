// `trackride ride-metrics SIGNAL.csv --out METRICS.json`: the ride metrics of
// a measured (or simulated) acceleration signal, uniformly sampled, with the
// same filters and definitions as a run's summary (docs/RIDE.md).
#include "ride_metrics.hpp"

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

Signal read_signal(const RideMetricsOptions& o) {
  const std::string& path = o.signal_file;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw trackride::InputError(path, "", "cannot open file");
  const std::string az_name = o.point.empty() ? "az_mps2" : o.point + "_az_mps2";
  const std::string ax_name = o.point.empty() ? "ax_mps2" : o.point + "_ax_mps2";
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
  auto column = [&](const std::string& name) -> long {
    for (std::size_t c = 0; c < header.size(); ++c)
      if (header[c] == name) return static_cast<long>(c);
    return -1;
  };
  const long ct = column("t_s"), cz = column(az_name), cx = column(ax_name);
  if (ct < 0 || cz < 0) fail("the header needs columns t_s and " + az_name + (o.point.empty() ? " (and optionally ax_mps2)" : ""));
  Signal s;
  s.has_ax = cx >= 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (o.stop && line_no % 65536 == 0 && o.stop->load() != 0) throw Interrupted{o.stop->load()};
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split(line);
    auto number = [&](long c, const std::string& name) {
      if (c >= static_cast<long>(f.size())) fail("has no " + name);
      const std::string& text = f[static_cast<std::size_t>(c)];
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !std::isfinite(v)) fail(name + " '" + text.substr(0, 24) + "' is not a finite number");
      return v;
    };
    s.t.push_back(number(ct, "t_s"));
    s.az.push_back(number(cz, az_name));
    s.ax.push_back(s.has_ax ? number(cx, ax_name) : 0.0);
    s.line.push_back(line_no);
  }
  if (const auto p = trackride::ride_signal_problem(s.t)) {
    if (p->sample == trackride::RideSignalProblem::kWholeSignal) throw trackride::InputError(path, "t_s", p->problem);
    line_no = s.line[p->sample];
    fail(p->problem);
  }
  return s;
}

}  // namespace

int ride_metrics_command(const RideMetricsOptions& o) {
  Signal s;
  try {
    s = read_signal(o);
  } catch (const Interrupted& i) {
    std::fprintf(stderr, "trackride: ride-metrics interrupted; %s not written\n", o.out_file.c_str());
    return 128 + i.signal;
  }
  const double rate = static_cast<double>(s.t.size() - 1) / (s.t.back() - s.t.front());
  const std::vector<double> no_ax;
  trackride::RideMetrics metrics;
  try {
    metrics = trackride::ride_metrics(s.t, s.az, s.has_ax ? s.ax : no_ax, o.settle_s);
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

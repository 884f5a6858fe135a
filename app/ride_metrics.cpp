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
    const double t = number(ct, "t_s");
    if (!s.t.empty() && !(t > s.t.back())) fail("t_s does not increase");
    s.t.push_back(t);
    s.az.push_back(number(cz, az_name));
    s.ax.push_back(s.has_ax ? number(cx, ax_name) : 0.0);
    // Uniform: every interval within 1e-6 of the first (plus rounding of the written digits).
    if (s.t.size() >= 3) {
      const double dt0 = s.t[1] - s.t[0], dt = s.t.back() - s.t[s.t.size() - 2];
      if (std::abs(dt - dt0) > 1e-6 * dt0 + 1e-9 * std::abs(t))
        fail("t_s is not uniformly sampled (an interval of " + std::to_string(dt) + " s after " +
             std::to_string(dt0) + " s)");
    }
  }
  if (s.t.size() < 2) fail("too few samples: " + std::to_string(s.t.size()));
  const double rate = static_cast<double>(s.t.size() - 1) / (s.t.back() - s.t.front());
  if (!(rate >= trackride::kMinRideSampleRate_hz))
    throw trackride::InputError(path, "t_s", "sampled at " + std::to_string(rate) + " Hz, below the " +
                                                 std::to_string(static_cast<int>(trackride::kMinRideSampleRate_hz)) +
                                                 " Hz the weightings need");
  if (s.t.back() - s.t.front() < 1.0)
    throw trackride::InputError(path, "t_s", "too few samples: " + std::to_string(s.t.size()) +
                                                 " cover less than the 1 s the running RMS needs");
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
  trackride::RideMeter meter(rate, s.t.front());
  for (std::size_t k = 0; k < s.t.size(); ++k) meter.add(s.t[k], s.az[k], s.ax[k]);
  nlohmann::json j = trackride::ride_metrics_to_json(meter.finish());
  if (!s.has_ax) j.erase("longitudinal");
  trackride::write_text_file(o.out_file, j.dump(2) + "\n");
  std::printf("%s: %zu samples at %.6g Hz: a_w %.4g m/s^2, absorbed power %.4g W, peak %.4g g -> %s\n",
              o.signal_file.c_str(), s.t.size(), rate, j["vertical"]["aw_rms_mps2"].get<double>(),
              j["vertical"]["absorbed_power_W"].get<double>(), j["vertical"]["peak_accel_g"].get<double>(),
              o.out_file.c_str());
  return 0;
}

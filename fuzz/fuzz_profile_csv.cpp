// libFuzzer target: a road profile CSV, then the road it makes and the wheel
// trajectory over up to 5 m of it. Every input must end in a trajectory with
// finite values, an InputError, or the trajectory's documented refusals: a
// road too sharp for its grid (std::domain_error), a grid that cannot be
// formed at these coordinates (std::invalid_argument); a run maps both to
// InputError. Any coordinates a scenario accepts are tried, 1e300 included.
#include <cmath>
#include <stdexcept>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "trackride/json_input.hpp"
#include "trackride/road.hpp"
#include "trackride/scenario.hpp"
#include "trackride/trajectory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::vector<double> x, y;
  try {
    trackride::read_profile_csv(in, "fuzz.csv", x, y);
  } catch (const trackride::InputError&) {
    return 0;
  }
  for (auto interpolation : {trackride::ProfileRoad::Interpolation::kCubic,
                             trackride::ProfileRoad::Interpolation::kLinear}) {
    const trackride::ProfileRoad road(x, y, interpolation);
    const double from = x.front() - 1.0, to = std::min(x.back() + 1.0, from + 5.0);
    try {
      const auto t = trackride::Trajectory::build(road, 0.3, from, to, 0.01);
      for (double s = from; s <= to; s += 0.013)
        if (!std::isfinite(t.at(s).y_m) || !std::isfinite(t.at(s).slope)) std::abort();
    } catch (const std::domain_error&) {
    } catch (const std::invalid_argument&) {
    }
  }
  return 0;
}

// libFuzzer target: a sweep table as --resume reads it back (sweep.csv or
// sweep.partial.csv of a two-axis sweep of 6 cases, values of three JSON
// types). Every input must end in the rows it holds or an InputError naming
// the line; a row kept must be a case of the sweep with its own values and
// fingerprint.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "trackride/errors.hpp"
#include "trackride/sweep.hpp"
#include "trackride/sweep_table.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<trackride::SweepCase> cases =
      trackride::expand_sweep({{"speed_kmh", {"20", "\"fast\"", "40.5"}}, {"road.frequency_per_m", {"0.1", "0.2"}}});
  static const std::vector<std::string> fingerprints = {"f0", "f1", "f2", "f3", "f4", "f5"};
  static const std::string header = trackride::sweep_table_header({"speed_kmh", "road.frequency_per_m"});
  // The input is the table after its header, so that mutations reach the rows.
  const std::string text = header + "\n" + std::string(reinterpret_cast<const char*>(data), size);
  try {
    const trackride::SweepTableRows t = trackride::read_sweep_table(text, "fuzz.csv", header, cases, fingerprints);
    for (const auto& [index, line] : t.rows)
      if (index < 0 || index >= static_cast<int>(cases.size()) ||
          line.compare(0, std::to_string(index).size() + 1, std::to_string(index) + ",") != 0 ||
          line.substr(line.rfind(',') + 1) != fingerprints[static_cast<std::size_t>(index)])
        std::abort();
  } catch (const trackride::InputError&) {
  }
  return 0;
}

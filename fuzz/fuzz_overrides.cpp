// libFuzzer target: `--set` assignments (one per line) applied to the Fig 4
// scenario. Every input must end in a scenario or an InputError.
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "trackride/json_input.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const nlohmann::json base =
      trackride::parse_json_file(TRACKRIDE_SOURCE_DIR "/scenarios/paper/fig4_sine015_60kmh.json");
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  std::vector<std::string> sets;
  for (std::string line; std::getline(lines, line) && sets.size() < 16;) sets.push_back(line);
  try {
    trackride::scenario_from_json(base, "fuzz.json", TRACKRIDE_SOURCE_DIR "/scenarios/paper", sets);
  } catch (const trackride::InputError&) {
  }
  return 0;
}

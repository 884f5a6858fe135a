// libFuzzer target: a scenario file, as `trackride run` reads it (vehicle
// inline or a path, road, solver, sweep list). Every input must end in a
// scenario or an InputError; any other exception or a crash is a finding.
#include <cstdint>
#include <string>

#include "trackride/json_input.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/sweep_json.hpp"
#include "trackride/sweep.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json root = nlohmann::json::parse(data, data + size, nullptr, false);
  if (root.is_discarded()) return 0;  // not JSON: parse_json_file's message, tested elsewhere
  try {
    trackride::scenario_from_json(root, "fuzz.json", TRACKRIDE_SOURCE_DIR "/scenarios/paper", {});
    trackride::expand_sweep(trackride::read_sweep_axes(root, "fuzz.json"));
  } catch (const trackride::InputError&) {
  }
  return 0;
}

// libFuzzer target: a vehicle file (read_vehicle). Every input must end in
// parameters or an InputError; any other exception or a crash is a finding.
#include <cstdint>

#include "trackride/json_input.hpp"
#include "trackride/vehicle_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json root = nlohmann::json::parse(data, data + size, nullptr, false);
  if (root.is_discarded()) return 0;
  try {
    trackride::read_vehicle(root, "fuzz.json", "");
  } catch (const trackride::InputError&) {
  }
  return 0;
}

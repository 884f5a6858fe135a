// Vehicle files (internal header): one reader per JSON section, then the
// layout checks and the band compliance. Units are in every key; every
// failure is an InputError naming the file and the dotted key.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "trackride/errors.hpp"
#include "trackride/vehicle.hpp"

namespace trackride {

/// Vehicle parameters from a JSON object (`prefix`: its dotted path in
/// `file`, "" when the file is the vehicle), validated: each section is read
/// and range-checked, then validate_layout(), then the band's compliance.
VehicleParams read_vehicle(const nlohmann::json& object, const std::string& file,
                           const std::string& prefix);

/// Refuses layouts the model cannot represent, naming the key to change: at
/// least two pivots, rear to front; the sprocket at one end and the idler at
/// the other; at full droop (the free angle or the rebound stop) no wheel
/// inside the sprocket or the idler, the wheels in order, each reaching below
/// the sprocket and the idler. (Each section's own ranges, the droop angle in
/// (0, pi/2) among them, are checked as it is read.)
void validate_layout(const VehicleParams& v, const std::string& file, const std::string& prefix);

}  // namespace trackride

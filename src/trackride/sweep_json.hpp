// The sweep list on parsed JSON (internal header; sweep.hpp holds the public
// entry point, which reads the file).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "trackride/sweep.hpp"

namespace trackride {

/// The scenario's "sweep" list (see sweep.hpp's read_sweep_axes).
std::vector<SweepAxis> read_sweep_axes(const nlohmann::json& scenario_root, const std::string& file);

}  // namespace trackride

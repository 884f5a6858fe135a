// Scenario and sweep readers on parsed JSON (internal header): the library
// parses a file once and hands these the object (scenario.hpp and sweep.hpp
// hold the public entry points).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "trackride/road.hpp"
#include "trackride/scenario.hpp"
#include "trackride/sweep.hpp"

namespace trackride {

/// load_scenario() from a parsed object; `path` names it in messages and
/// relative paths (vehicle, profile, trajectory files) are resolved against
/// `base_dir`.
Scenario scenario_from_json(nlohmann::json root, const std::string& path,
                            const std::string& base_dir, const std::vector<std::string>& overrides);

/// Builds a road from its JSON object; relative profile files are resolved
/// against `base_dir`. Throws InputError.
std::shared_ptr<const Road> read_road(const nlohmann::json& object, const std::string& file,
                                      const std::string& base_dir);

/// The scenario's "sweep" list (see sweep.hpp's read_sweep_axes).
std::vector<SweepAxis> read_sweep_axes(const nlohmann::json& scenario_root, const std::string& file);

}  // namespace trackride

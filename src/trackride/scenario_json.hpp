// Scenario readers on parsed JSON (internal header): the library parses a
// file once and hands these the object (scenario.hpp holds the public entry
// points).
#pragma once

#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "trackride/road.hpp"
#include "trackride/scenario.hpp"

namespace trackride {

/// load_scenario() from a parsed object; `path` names it in messages and
/// relative paths (vehicle, profile, trajectory files) are resolved against
/// `base_dir`; `reuse` as for scenario_from_text. With `files`, every file it
/// names is read through it (InputFiles: once, whoever asks).
Scenario scenario_from_json(nlohmann::json root, const std::string& path,
                            const std::string& base_dir, const std::vector<std::string>& overrides,
                            const std::atomic<int>* stop = nullptr, ScenarioReuse* reuse = nullptr,
                            const InputFiles* files = nullptr);

/// The scenario object a run of it sees: the vehicle file inlined, every
/// override applied, and under "_file_contents" a fingerprint (FNV-1a) of
/// each file it names (a road profile, a trajectory; "unreadable: ..." for
/// one it cannot read). Two runs whose expanded scenarios are equal compute
/// the same thing. The files are read through `files`, so that the bytes
/// fingerprinted are those scenario_from_json with it runs on. Throws
/// InputError.
nlohmann::json expanded_scenario(const nlohmann::json& root, const std::string& path, const std::string& base_dir,
                                 const std::vector<std::string>& overrides, const InputFiles& files);

/// FNV-1a (64 bit) of `bytes` as 16 hex digits: a fingerprint for telling
/// inputs apart, not a security hash.
std::string fingerprint_hex(const std::string& bytes);

/// Builds a road from its JSON object; relative profile files are resolved
/// against `base_dir`. Throws InputError, or Interrupted once *stop is set
/// while a random road is generated.
std::shared_ptr<const Road> read_road(const nlohmann::json& object, const std::string& file,
                                      const std::string& base_dir, const std::atomic<int>* stop = nullptr,
                                      const InputFiles* files = nullptr);

}  // namespace trackride

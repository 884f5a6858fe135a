// Run summaries as JSON (internal header): the one place a RunSummary's
// fields get their summary.json names; sweep tables read them from here.
#pragma once

#include <nlohmann/json.hpp>

#include "trackride/run.hpp"

namespace trackride {

nlohmann::json summary_to_json(const RunSummary& summary);

}  // namespace trackride

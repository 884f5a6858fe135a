// Run summaries as JSON (internal header): the one place a RunSummary's
// fields get their summary.json names; sweep tables read them from here.
#pragma once

#include <nlohmann/json.hpp>

#include "trackride/run.hpp"

namespace trackride {

nlohmann::json summary_to_json(const RunSummary& summary);
/// {"vertical": {aw_rms_mps2, vdv_mps175, mtvv_mps2, crest_factor, absorbed_power_W,
/// peak_accel_g}, "longitudinal": {the first four}, duration_s, sample_rate_hz}.
nlohmann::json ride_metrics_to_json(const RideMetrics& metrics);

}  // namespace trackride

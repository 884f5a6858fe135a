// `trackride ride-metrics`: see ride_metrics.cpp.
#pragma once

#include <atomic>
#include <string>

struct RideMetricsOptions {
  std::string signal_file;  ///< CSV with t_s, az_mps2 and optionally ax_mps2
  std::string point;        ///< if set, read <point>_az_mps2 and <point>_ax_mps2 (a trackride time series)
  std::string out_file;     ///< METRICS.json
  /// If set, a CSV of the signal's impulses: t_s and dvz_mps (optionally
  /// dvx_mps; with `point`, <point>_dvz_mps...), a run's impacts.csv
  std::string impacts_file;
  double settle_s = 5.0;    ///< the filters settle this long before the window opens (kRideSettle_s)
  const std::atomic<int>* stop = nullptr;  ///< set by a signal: reading stops, nothing is written
};

/// Returns 0, or 128 + the signal if one stopped it; throws
/// trackride::InputError (exit 2) for a bad signal.
int ride_metrics_command(const RideMetricsOptions& options);

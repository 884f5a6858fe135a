// `trackride mobility`: see mobility.cpp.
#pragma once

#include <string>
#include <vector>

#include "trackride/mobility.hpp"

struct MobilityOptions {
  std::vector<std::string> vehicle_files;
  std::string out_dir;
  trackride::MobilitySettings settings;
  bool resume = false;  ///< keep the courses DIR/rows/ has from the same vehicle and settings
  std::vector<std::string> courses;  ///< measured courses as FILE:RATING_IN
  bool only_courses = false;         ///< no generated roughness courses, no obstacles
  std::string shard;                 ///< "K/N": only those of the study's courses (empty: all)
};

/// Returns 0 when every row was found, 1 when some failed (their rows say
/// why), 128 + the signal if one stopped it.
int mobility_command(const MobilityOptions& options);

/// `trackride mobility-merge SHARD_DIR... --out DIR`: 0, or 1 when some rows failed.
int mobility_merge_command(const std::vector<std::string>& shard_dirs, const std::string& out_dir);

// The sweep table (sweep.csv, sweep.partial.csv): one row per case, the
// swept values, the status and the summary's figures, and how --resume reads
// it back.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "trackride/sweep.hpp"

namespace trackride {

/// "case,<swept keys>,status,error,<sweep_summary_fields()>,fingerprint".
std::string sweep_table_header(const std::vector<std::string>& keys);

/// Case c's row: its values as the table writes them (floats %.10g), "ok" or
/// "failed" with the error, the summary's fields and the case's fingerprint
/// (SweepScenario::fingerprint: what the row was computed from), so that a
/// row is only ever taken for the sweep that made it.
std::string sweep_table_row(const SweepCase& c, const CaseOutcome& out, const std::string& fingerprint);

struct SweepTableRows {
  std::map<int, std::string> rows;  ///< finished rows by case index
  std::size_t cut_line = 0;         ///< a last line without its newline (dropped), or 0
};

/// Reads the text of a table written for `cases` under `header`. Every row is
/// checked: its field count, its case number, its swept values against that
/// case's, its status and, where `fingerprints` (one per case) are given, its
/// fingerprint against that case's. A last row cut short (no final newline:
/// the run was killed while writing it) is dropped, so that case runs again;
/// any other bad row, or another header, throws InputError naming `name` and
/// the line, and ending with `advice` (what to do about it).
SweepTableRows read_sweep_table(const std::string& text, const std::string& name, const std::string& header,
                                const std::vector<SweepCase>& cases, const std::vector<std::string>& fingerprints,
                                const std::string& advice = "remove the file or run without --resume");

/// The fields of one row or header as the table writes them (quotes undone).
std::vector<std::string> sweep_table_fields(const std::string& line);

}  // namespace trackride

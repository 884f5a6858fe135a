// The sweep table (sweep.csv, sweep.partial.csv): its header and rows as
// written, and read back for --resume with every row checked.
#include "trackride/sweep_table.hpp"

#include <cstdio>

#include "trackride/errors.hpp"
#include "trackride/output.hpp"
#include "trackride/summary_json.hpp"

namespace trackride {
namespace {

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string q = "\"";
  for (char c : text) q += (c == '"') ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return q + "\"";
}

std::string csv_value(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return csv_field(v.get<std::string>());
  if (v.is_number_float()) {
    std::string text;
    append_g10(text, v.get<double>());
    return text;
  }
  return csv_field(v.dump());
}

// The fields of one CSV line (quotes as csv_field writes them); false when a
// quote is left open.
bool split_csv(const std::string& line, std::vector<std::string>& fields) {
  fields.assign(1, std::string());
  bool quoted = false;
  for (std::size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (quoted) {
      if (c == '"' && k + 1 < line.size() && line[k + 1] == '"') {
        fields.back() += '"';
        ++k;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return !quoted;
}

}  // namespace

std::string sweep_table_row(const SweepCase& c, const CaseOutcome& out, const std::string& fingerprint) {
  std::string row = std::to_string(c.index);
  auto field = [&row](const std::string& text) {
    row.push_back(',');
    row.append(text);
  };
  for (const auto& v : c.values) field(csv_value(nlohmann::json::parse(v)));
  field(out.ok ? "ok" : "failed");
  field(out.ok ? std::string() : csv_field(out.error));
  nlohmann::json summary = out.ok ? summary_to_json(out.summary) : nlohmann::json::object();
  if (summary.contains("timing")) summary.update(summary["timing"]);  // wall_time_s is a column
  for (const std::string& f : sweep_summary_fields())
    field(summary.contains(f) ? csv_value(summary[f]) : std::string());
  field(csv_field(fingerprint));
  return row;
}

std::vector<std::string> sweep_table_fields(const std::string& line) {
  std::vector<std::string> fields;
  split_csv(line, fields);
  return fields;
}

std::string sweep_table_header(const std::vector<std::string>& keys) {
  std::string header = "case";
  for (const auto& k : keys) header.append(",").append(csv_field(k));
  header.append(",status,error");
  for (const std::string& f : sweep_summary_fields()) header.append(",").append(f);
  header.append(",fingerprint");
  return header;
}

SweepTableRows read_sweep_table(const std::string& text, const std::string& name, const std::string& header,
                                const std::vector<SweepCase>& cases, const std::vector<std::string>& fingerprints,
                                const std::string& advice) {
  SweepTableRows out;
  std::map<int, std::string>& rows = out.rows;
  std::vector<std::string> header_fields, fields;
  split_csv(header, header_fields);
  std::size_t begin = 0, line_no = 0;
  while (begin < text.size()) {
    ++line_no;
    const std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      out.cut_line = line_no;
      break;
    }
    const std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    auto refuse = [&](const std::string& problem) {
      throw InputError(name, "line " + std::to_string(line_no),
                                  problem + "; " + advice);
    };
    if (line_no == 1) {
      if (line != header) throw InputError(name, "", "made by a different sweep (its header differs); " + advice);
      continue;
    }
    if (!split_csv(line, fields) || fields.size() != header_fields.size())
      refuse("has " + std::to_string(fields.size()) + " fields, the header " + std::to_string(header_fields.size()));
    // Kept verbatim in the final table, so it must be as written: each field
    // quoted exactly when csv_field quotes it (found by fuzzing: '""0,...'
    // read as case 0).
    std::string canonical;
    for (std::size_t f = 0; f < fields.size(); ++f) canonical.append(f ? "," : "").append(csv_field(fields[f]));
    if (canonical != line) refuse("is not quoted as trackride writes its rows");
    const std::string& index = fields[0];
    // As the table writes it: decimal digits, no leading zero (found by
    // fuzzing: "00" was taken for case 0).
    if (index.empty() || index.size() > 9 || index.find_first_not_of("0123456789") != std::string::npos ||
        (index.size() > 1 && index[0] == '0') || std::stol(index) >= static_cast<long>(cases.size()))
      refuse("'" + index.substr(0, 20) + "' is not a case number of this sweep (0 to " +
             std::to_string(cases.size() - 1) + ")");
    const SweepCase& c = cases[std::stoul(index)];
    for (std::size_t a = 0; a < c.values.size(); ++a)
      if (fields[1 + a] != csv_value(nlohmann::json::parse(c.values[a])))
        refuse("case " + index + " has " + header_fields[1 + a] + " = " + fields[1 + a] + ", this sweep " +
               csv_value(nlohmann::json::parse(c.values[a])));
    const std::string& status = fields[1 + c.values.size()];
    if (status != "ok" && status != "failed") refuse("status '" + status.substr(0, 20) + "' is neither ok nor failed");
    // A row is the sweep's only if it was computed from what this sweep's
    // case computes (found by a hostile user: a fresh sweep's --resume took
    // an older sweep's rows, left in sweep.csv, for its own).
    if (!fingerprints.empty() && fields.back() != fingerprints.at(c.index))
      refuse("case " + index + " was computed by another sweep (fingerprint " + fields.back().substr(0, 20) +
             ", this sweep's " + fingerprints.at(c.index) + ")");
    rows[c.index] = line;
  }
  return out;
}


}  // namespace trackride

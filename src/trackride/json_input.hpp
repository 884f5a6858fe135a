// Input edge (internal header): typed, range-checked reads from JSON objects.
// Every failure is an InputError whose message is one line: "FILE: KEY: what
// is wrong". The readers of each file kind build on it (vehicle_input,
// scenario, sweep).
#pragma once

#include <nlohmann/json.hpp>
#include <fstream>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "trackride/errors.hpp"
#include "trackride/vehicle.hpp"

namespace trackride {

enum class Range { kAny, kPositive, kNonNegative };

/// Reads the fields of one JSON object; finish() rejects keys never read
/// (keys starting with '_' are comments and always allowed).
class JsonObjectReader {
 public:
  /// `prefix` is the dotted path of this object inside the file ("" at the top).
  JsonObjectReader(const nlohmann::json& object, std::string file, std::string prefix);
  bool has(const std::string& key) const;
  double number(const std::string& key, Range range);
  double number_or(const std::string& key, Range range, double fallback);
  std::string string(const std::string& key);
  std::string string_or(const std::string& key, const std::string& fallback);
  bool boolean_or(const std::string& key, bool fallback);
  Vec2 point(const std::string& key);
  std::vector<Vec2> points(const std::string& key);
  std::vector<double> numbers(const std::string& key);
  const nlohmann::json& raw(const std::string& key);
  JsonObjectReader object(const std::string& key);
  /// Throws for the first unknown key.
  void finish() const;
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;
  const std::string& file() const { return file_; }
  std::string path(const std::string& key) const;

 private:
  const nlohmann::json& get(const std::string& key);
  const nlohmann::json& object_;
  std::string file_, prefix_;
  std::set<std::string> used_;
};

/// Opens an input file, refusing one that is not a regular file (a device or
/// a pipe, /dev/zero or /dev/stdin, could be read forever): InputError naming
/// the path, "not a regular file" or "cannot open file" (with `kind`, "not a
/// regular file (cannot open <kind>)" or "cannot open <kind>").
std::ifstream open_input_file(const std::string& path, const std::string& kind = "");
/// Parses a JSON file; throws InputError for a missing file or bad syntax.
nlohmann::json parse_json_file(const std::string& path);
/// Parses JSON text; `name` names it in messages. Both refuse nesting
/// deeper than 64 levels and numbers beyond double range (InputError).
nlohmann::json parse_json_text(const std::string& text, const std::string& name);
/// The same, or nullopt where the text is not JSON (a --set value taken as
/// a string); nesting too deep still throws InputError.
std::optional<nlohmann::json> try_parse_json_text(const std::string& text, const std::string& name);

}  // namespace trackride

#include "trackride/json_input.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

namespace trackride {
namespace {

std::string describe(const nlohmann::json& v) {
  if (v.is_array()) return "an array of " + std::to_string(v.size());
  if (v.is_object()) return "an object of " + std::to_string(v.size()) + " keys";
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 40) + "..." : s;
}

}  // namespace

JsonObjectReader::JsonObjectReader(const nlohmann::json& object, std::string file,
                                   std::string prefix)
    : object_(object), file_(std::move(file)), prefix_(std::move(prefix)) {
  if (!object_.is_object()) throw InputError(file_, prefix_, "must be a JSON object");
}

std::string JsonObjectReader::path(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void JsonObjectReader::fail(const std::string& key, const std::string& problem) const {
  throw InputError(file_, path(key), problem);
}

// A null value (`--set key=null`) counts as absent.
bool JsonObjectReader::has(const std::string& key) const {
  return object_.contains(key) && !object_.at(key).is_null();
}

const nlohmann::json& JsonObjectReader::get(const std::string& key) {
  if (!has(key)) fail(key, "missing");
  used_.insert(key);
  return object_.at(key);
}

const nlohmann::json& JsonObjectReader::raw(const std::string& key) { return get(key); }

double JsonObjectReader::number(const std::string& key, Range range) {
  const nlohmann::json& v = get(key);
  if (!v.is_number()) fail(key, "must be a number, got " + describe(v));
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(key, "must be finite");
  if (range == Range::kPositive && !(x > 0.0)) fail(key, "must be > 0, got " + describe(v));
  if (range == Range::kNonNegative && !(x >= 0.0)) fail(key, "must be >= 0, got " + describe(v));
  return x;
}

double JsonObjectReader::number_or(const std::string& key, Range range, double fallback) {
  return has(key) ? number(key, range) : fallback;
}

std::string JsonObjectReader::string(const std::string& key) {
  const nlohmann::json& v = get(key);
  if (!v.is_string()) fail(key, "must be a string, got " + describe(v));
  return v.get<std::string>();
}

std::string JsonObjectReader::string_or(const std::string& key, const std::string& fallback) {
  return has(key) ? string(key) : fallback;
}

bool JsonObjectReader::boolean_or(const std::string& key, bool fallback) {
  if (!has(key)) return fallback;
  const nlohmann::json& v = get(key);
  if (!v.is_boolean()) fail(key, "must be true or false");
  return v.get<bool>();
}

std::vector<double> JsonObjectReader::numbers(const std::string& key) {
  const nlohmann::json& v = get(key);
  if (!v.is_array()) fail(key, "must be an array of numbers");
  std::vector<double> out;
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!v[k].is_number() || !std::isfinite(v[k].get<double>()))
      fail(key, "element " + std::to_string(k + 1) + " must be a finite number");
    out.push_back(v[k].get<double>());
  }
  return out;
}

Vec2 JsonObjectReader::point(const std::string& key) {
  const std::vector<double> xy = numbers(key);
  if (xy.size() != 2) fail(key, "must be [x, y]");
  return {xy[0], xy[1]};
}

std::vector<Vec2> JsonObjectReader::points(const std::string& key) {
  const nlohmann::json& v = get(key);
  if (!v.is_array()) fail(key, "must be an array of [x, y] pairs");
  std::vector<Vec2> out;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const auto& e = v[k];
    if (!e.is_array() || e.size() != 2 || !e[0].is_number() || !e[1].is_number() ||
        !std::isfinite(e[0].get<double>()) || !std::isfinite(e[1].get<double>()))
      fail(key, "element " + std::to_string(k + 1) + " must be [x, y] of finite numbers");
    out.emplace_back(e[0].get<double>(), e[1].get<double>());
  }
  return out;
}

JsonObjectReader JsonObjectReader::object(const std::string& key) {
  return JsonObjectReader(get(key), file_, path(key));
}

void JsonObjectReader::finish() const {
  for (const auto& item : object_.items())
    if (!used_.count(item.key()) && !item.value().is_null() && (item.key().empty() || item.key()[0] != '_'))
      fail(item.key(), "unknown key");
}

namespace {

// Nesting deeper than any scenario needs is refused while parsing: a
// document nested 60,000 deep would otherwise exhaust the stack in whatever
// walks it recursively (dump, compare, destroy).
constexpr int kMaxJsonDepth = 64;

template <class Source>
nlohmann::json parse_json_limited(Source&& source, const std::string& name) {
  const nlohmann::json::parser_callback_t limit = [&name](int depth, nlohmann::json::parse_event_t,
                                                          nlohmann::json&) {
    if (depth > kMaxJsonDepth)
      throw InputError(name, "", "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    return true;
  };
  return nlohmann::json::parse(std::forward<Source>(source), limit);
}

template <class Source>
nlohmann::json parse_or_throw(Source&& source, const std::string& name) {
  try {
    return parse_json_limited(std::forward<Source>(source), name);
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    const auto pos = what.find("parse error");
    throw InputError(name, "", "malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
  } catch (const nlohmann::json::out_of_range& e) {
    std::string what = e.what();
    const auto pos = what.find("number overflow");
    throw InputError(name, "", "a number is out of range: " + (pos == std::string::npos ? what : what.substr(pos)));
  }
}

}  // namespace

std::ifstream open_input_file(const std::string& path, const std::string& kind) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    throw InputError(path, "", kind.empty() ? "not a regular file" : "not a regular file (cannot open " + kind + ")");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open " + (kind.empty() ? std::string("file") : kind));
  return in;
}

nlohmann::json parse_json_file(const std::string& path) {
  std::ifstream in = open_input_file(path);
  return parse_or_throw(in, path);
}

nlohmann::json parse_json_text(const std::string& text, const std::string& name) {
  return parse_or_throw(text, name);
}

std::optional<nlohmann::json> try_parse_json_text(const std::string& text, const std::string& name) {
  try {
    return parse_json_limited(text, name);
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

}  // namespace trackride

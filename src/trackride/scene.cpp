#include "trackride/scene.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "trackride/viewer_html.hpp"  // kViewerHtml, generated from viewer.html by CMake

namespace trackride {
namespace {

double r4(double v) { return std::round(v * 1e4) / 1e4; }
nlohmann::json point(const Vec2& p) { return {r4(p.x()), r4(p.y())}; }

// A schematic hull round the running gear, in the chassis frame.
nlohmann::json hull(const VehicleParams& p) {
  double bottom = p.p_CS_C.y();
  for (const Vec2& b : p.p_CB_C) bottom = std::max(bottom, b.y());
  const double rear = std::min(p.p_CS_C.x(), p.p_CI_C.x()) - 0.3;
  const double front = std::max(p.p_CS_C.x(), p.p_CI_C.x()) + 0.3;
  const double top = bottom + 1.4;
  const double front_y = (p.sprocket_at_front ? p.p_CS_C : p.p_CI_C).y();
  return {{rear, bottom + 0.05}, {front - 0.6, bottom + 0.05}, {front, front_y + 0.25},
          {front - 0.2, top}, {rear, top}};
}

}  // namespace

std::string scene_json(const Model& model, const Road& road, const RunResult& result) {
  if (result.samples.empty()) throw std::invalid_argument("scene_json: no samples");
  const VehicleParams& p = model.vehicle();
  const int n = model.wheel_count();
  nlohmann::json scene;
  scene["vehicle"] = {{"name", p.name}, {"wheel_radius_m", p.wheel_radius_m},
                      {"sprocket_radius_m", p.sprocket_radius_m}, {"idler_radius_m", p.idler_radius_m},
                      {"wheels", n}, {"sprocket_at_front", p.sprocket_at_front}, {"hull", hull(p)}};
  double x_lo = result.samples.front().y[0], x_hi = x_lo;
  for (const Sample& s : result.samples) {
    x_lo = std::min(x_lo, s.y[0]);
    x_hi = std::max(x_hi, s.y[0]);
  }
  const double margin = p.half_length_m() + 3.0;
  nlohmann::json& road_pts = scene["road"];
  std::size_t hint = 0;
  for (double x = x_lo - margin; x <= x_hi + margin; x += 0.02)
    road_pts.push_back({r4(x), r4(road.at(x, hint).y_m)});

  Evaluation ev = model.make_evaluation();
  nlohmann::json& times = scene["t_s"];
  nlohmann::json& frames = scene["frames"];
  for (const Sample& s : result.samples) {
    if (!model.evaluate(s.y.data(), s.modes, ev)) continue;  // run.cpp refuses such a run anyway
    const Vec2 r_c{s.y[0], s.y[1]};
    const Rotation chassis(s.y[2]);
    auto ground = [&](const Vec2& in_chassis) { return point(r_c + chassis * in_chassis); };
    nlohmann::json f;
    f["c"] = {r4(s.y[0]), r4(s.y[1]), r4(s.y[2])};
    f["s"] = ground(p.p_CS_C);
    f["i"] = ground(p.p_CI_C);
    for (int i = 0; i < n; ++i) {
      const WheelState& w = ev.wheels[i];
      const int state = s.modes[i] == WheelMode::kHeld      ? 2
                        : s.modes[i] == WheelMode::kContact ? 1
                        : s.modes[i] == WheelMode::kPenalty ? (w.penetration_m > 0.0 ? 1 : 0)
                                                            : 0;
      f["p"].push_back(point(w.p_B));
      f["w"].push_back({r4(w.p_W.x()), r4(w.p_W.y()), state, std::round(w.load_N), r4(w.normal.x()),
                        r4(w.normal.y())});
    }
    for (int j = 0; j < n + 2; ++j) {
      f["band"].push_back({ground(ev.band.depart_m[j])[0], ground(ev.band.depart_m[j])[1],
                           ground(ev.band.arrive_m[j])[0], ground(ev.band.arrive_m[j])[1]});
      f["wrap"].push_back(r4(ev.band.wrap_rad[j]));
    }
    times.push_back(r4(s.t_s));
    frames.push_back(std::move(f));
  }
  return scene.dump();
}

std::string viewer_html(const std::string& scene_json_text, const std::string& title) {
  std::string data = scene_json_text;
  // Inside <script> a "</" would end the element early.
  for (std::size_t k = data.find("</"); k != std::string::npos; k = data.find("</", k + 3))
    data.replace(k, 2, "<\\/");
  std::string page = kViewerHtml;
  std::string safe_title;
  for (char c : title) safe_title += (c == '<') ? std::string("&lt;") : (c == '&') ? std::string("&amp;") : std::string(1, c);
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"@TITLE@", safe_title},
                                   {"@SCENE_JSON@", data}}) {
    auto at = page.find(key);
    if (at == std::string::npos) throw std::logic_error("viewer template lacks " + key);
    for (; at != std::string::npos; at = page.find(key, at + value.size())) page.replace(at, key.size(), value);
  }
  return page;
}

}  // namespace trackride

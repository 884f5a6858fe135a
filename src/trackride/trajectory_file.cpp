// Trajectory files (`trackride trajectory`, a scenario's `trajectory_file`):
// every node with 17 digits and every corner, so that a trajectory read back
// is the one written, bit for bit (docs/MODEL.md s4).
#include "trackride/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "trackride/errors.hpp"
#include "trackride/output.hpp"

namespace trackride {

void write_trajectory_csv(Trajectory& trajectory, const std::string& path, const std::atomic<int>* stop) {
  AtomicFile file(path);
  std::FILE* f = file.handle();
  const bool quintic = trajectory.fit() == TrajectoryFit::kQuintic;
  std::fprintf(f, "# trackride nominal wheel-centre trajectory\n# wheel_radius_m=%.17g\n# x_begin_m=%.17g\n"
               "# step_m=%.17g\n# fit=%s\n",
               trajectory.wheel_radius_m(), trajectory.x_begin_m(), trajectory.step_m(),
               trajectory_fit_name(trajectory.fit()));
  std::fputs(quintic ? "x_m,y_m,normal_angle_rad,slope,curvature_per_m\n" : "x_m,y_m,normal_angle_rad,slope\n", f);
  for_each_trajectory_node(
      trajectory,
      [f, quintic](const TrajectoryNode& n) {
        std::fprintf(f, "%.17g,%.17g,%.17g,%.17g", n.x_m, n.y_m, normal_angle_rad(n.slope), n.slope);
        if (quintic) std::fprintf(f, ",%.17g", n.curvature_per_m);
        std::fputc('\n', f);
        if (const TrajectoryCorner* c = n.corner)
          std::fprintf(f, "# corner=%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", c->x_m, c->y_m, c->slope_left,
                       c->curvature_left_per_m, c->slope_right, c->curvature_right_per_m, c->contact_left_m,
                       c->contact_right_m);
      },
      stop);
  file.commit();
}

void for_each_trajectory_node(Trajectory& trajectory, const std::function<void(const TrajectoryNode&)>& fn,
                              const std::atomic<int>* stop) {
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    const double x = trajectory.x_begin_m() + static_cast<double>(k) * trajectory.step_m();
    if (k >= trajectory.window_end()) trajectory.cover(x, x);
    if (stop && k % 65536 == 0 && stop->load() != 0) throw Interrupted(stop->load());
    fn({x, trajectory.node_y_m(k), trajectory.node_slope(k), trajectory.node_curvature_per_m(k),
        trajectory.corner_of_interval(k)});
  }
}

Trajectory read_trajectory_csv(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path + ": not a regular file");
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open trajectory file");
  return read_trajectory_csv(in, path);
}

Trajectory read_trajectory_csv(std::istream& in, const std::string& path) {
  std::string line;
  std::optional<double> radius, x_begin, step;
  std::vector<double> x, y, slope, curvature;
  std::vector<TrajectoryCorner> corners;
  std::vector<std::size_t> corner_lines;
  std::size_t line_no = 0, columns = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ": line " + std::to_string(line_no) + ": " + what);
  };
  // "# key=number" lines: the radius, and the grid written exactly.
  auto comment_number = [&](const std::string& key, std::optional<double>& value) {
    const auto pos = line.find(key + "=");
    if (pos == std::string::npos) return;
    char* end = nullptr;
    const std::string text = line.substr(pos + key.size() + 1);
    value = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || !std::isfinite(*value)) fail(key + "= is not a number");
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line.rfind("# corner=", 0) == 0) {  // the interval the last row begins holds a corner
      double v[8];
      const char* p = line.c_str() + 9;
      for (double& value : v) {
        char* end = nullptr;
        value = std::strtod(p, &end);
        if (end == p || !std::isfinite(value)) fail("# corner= needs 8 finite numbers");
        p = *end == ',' ? end + 1 : end;
      }
      if (*p != '\0' || columns != 5 || x.empty()) fail("# corner= must follow a row of a quintic trajectory");
      if (!(v[4] > v[2])) fail("# corner= slope_right must exceed slope_left");
      TrajectoryCorner c;
      c.node = x.size() - 1;
      c.x_m = v[0];
      c.y_m = v[1];
      c.slope_left = v[2];
      c.curvature_left_per_m = v[3];
      c.slope_right = v[4];
      c.curvature_right_per_m = v[5];
      c.contact_left_m = v[6];
      c.contact_right_m = v[7];
      corners.push_back(c);
      corner_lines.push_back(line_no);
      continue;
    }
    if (line[0] == '#') {
      comment_number("wheel_radius_m", radius);
      comment_number("x_begin_m", x_begin);
      comment_number("step_m", step);
      continue;
    }
    if (columns == 0) {
      if (line == "x_m,y_m,normal_angle_rad") columns = 3;  // earlier versions', 12 digits
      else if (line == "x_m,y_m,normal_angle_rad,slope") columns = 4;
      else if (line == "x_m,y_m,normal_angle_rad,slope,curvature_per_m") columns = 5;
      else fail("expected header x_m,y_m,normal_angle_rad[,slope[,curvature_per_m]]");
      continue;
    }
    std::istringstream row(line);
    double v[5];
    char comma = ',';
    bool ok = static_cast<bool>(row >> v[0]);
    for (std::size_t c = 1; ok && c < columns; ++c) ok = (row >> comma >> v[c]) && comma == ',';
    std::string rest;
    if (!ok || (row >> rest) || !std::all_of(v, v + columns, [](double d) { return std::isfinite(d); }) ||
        !(v[2] > 0.0 && v[2] < 3.14159265358979))
      fail("expected " + std::to_string(columns) + " finite numbers, normal_angle_rad in (0, pi)");
    x.push_back(v[0]);
    y.push_back(v[1]);
    slope.push_back(columns >= 4 ? v[3] : -std::cos(v[2]) / std::sin(v[2]));
    if (columns == 5) curvature.push_back(v[4]);
  }
  if (!radius || !(*radius > 0.0)) throw std::runtime_error(path + ": missing '# wheel_radius_m=' line");
  if (x.size() < 2) throw std::runtime_error(path + ": fewer than 2 trajectory rows");
  // The grid: as written (exactly), or from the first and last x of an earlier version's file.
  const double x0 = x_begin.value_or(x.front());
  const double h = step.value_or((x.back() - x.front()) / static_cast<double>(x.size() - 1));
  if (!(h > 0.0)) throw std::runtime_error(path + ": step_m= must be positive");
  for (std::size_t k = 0; k < x.size(); ++k)
    if (std::abs(x[k] - (x0 + static_cast<double>(k) * h)) > 1e-6 * h)
      throw std::runtime_error(path + ": x_m is not uniformly spaced at row " + std::to_string(k + 1));
  for (std::size_t c = 0; c < corners.size(); ++c) {
    const double x_node = x0 + static_cast<double>(corners[c].node) * h;
    if (!(corners[c].x_m >= x_node - 1e-9 * h && corners[c].x_m <= x_node + h * (1.0 + 1e-9)) ||
        corners[c].node + 1 >= x.size())
      throw std::runtime_error(path + ": line " + std::to_string(corner_lines[c]) +
                               ": # corner= x_m lies outside the interval its row begins");
  }
  return Trajectory(*radius, x0, h, std::move(y), std::move(slope), std::move(curvature), std::move(corners));
}

}  // namespace trackride

// Internal to the trajectory stage (trajectory*.cpp): how its nodes and
// corners are made from the road. trajectory_envelope.cpp max-rasterises the
// offset curve onto the grid (eqs 15-16); trajectory_exact.cpp polishes each
// node to the exact envelope and finds the corners between nodes (docs/MODEL.md
// s4).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "trackride/road.hpp"
#include "trackride/trajectory.hpp"

namespace trackride::envelope {

// Where a node's highest candidate touches the road: the abscissa s; on a
// smooth piece of road, the piece [lo, hi]; on a kink's arc (arc true) the
// road point is the corner at s, and [lo, hi] is the range of centre
// abscissae on its arc. Once polished (polish_node), dx_ds is the offset
// curve's rate dx/ds at s (1 on an arc, 0 where the polish kept the
// candidate). (Trivially constructible: a part's array of them is written by
// the rasteriser, node by node, never cleared.)
struct NodeContact {
  double s;
  double lo, hi;
  bool arc;
  double dx_ds;
};

// A node's height, slope and curvature (the quintic's exact envelope).
struct NodeValue {
  double y_m, slope, curvature_per_m;
};

// Max-rasterises the road's offset curve onto nodes k0 .. k0 + n - 1 of the
// grid x_begin + k step (`total` nodes): y[0, n) and slope[0, n), and with
// `contact` (n entries, or null) where each node's winning candidate touches
// the road. `cuts` are the smooth pieces' ends (the range's ends and the
// kinks between). The same nodes whatever part of the grid is built. Throws
// std::domain_error for a road that rises too sharply for the grid, or where
// no candidate reaches a node.
void rasterise(const Road& road, const std::vector<double>& cuts, double radius, double x_begin, double step,
               std::size_t total, std::size_t k0, std::size_t n, double* y, double* slope, NodeContact* contact);

// The exact envelope at node x from the candidate that won it (the quintic's
// node values; trajectory_exact.cpp says how): overwrites y and slope, sets
// curvature, and moves the contact to the root found.
void polish_node(const Road& road, double radius, double x, NodeContact& c, std::size_t& hint, double& y,
                 double& slope, double& curvature);

// Where the branch that carries a neighbouring node's contact reaches node x
// higher than y (the rasteriser's winner there was a lower branch's, as it
// can be beside a knot of a profile or a cusp: its candidates are only lower
// bounds, 1e-8 m apart there), the node takes that branch: y, slope,
// curvature and contact.
void raise_node(const Road& road, double radius, double x, const NodeContact& neighbour, NodeContact& c, double& y,
                double& slope, double& curvature);

// The corner of node interval `node`, [x_a, x_b], if the envelope has one
// there: where the contact jumps from the branch of the offset curve that
// carries node a to the one that carries node b (a wheel bridging a dip, a
// concave kink of the road), located exactly where the two branches meet.
std::optional<TrajectoryCorner> find_corner(const Road& road, double radius, std::size_t node, double x_a,
                                            double x_b, const NodeContact& a, const NodeContact& b);

}  // namespace trackride::envelope

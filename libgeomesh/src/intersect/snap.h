#pragma once
// Snapping before the exact intersection (src/intersect/snap.cpp): near contacts between
// surfaces (a vertex or an edge a few rounding errors from another surface) become common
// vertices, so that exact arithmetic does not resolve them into slivers too thin to survive
// rounding to doubles. Every change is checked first: it may not degenerate a face (exact), turn
// one over, nor make the surface intersect itself (exact).

#include <cstddef>
#include <vector>

#include "geomesh/core/model.h"

namespace geomesh::detail {

/// Diagonal of the bounding box of every vertex of the model.
double bounding_diagonal(const Model& model);

/// For each surface in `order` and each earlier one whose box is within `tol`: its vertices
/// onto the earlier surface, the earlier one's vertices onto it, and their near-crossing edges
/// split at a common point. \returns the number of vertices made common.
std::size_t snap_surfaces(Model& model, const std::vector<std::size_t>& order, double tol);

}  // namespace geomesh::detail

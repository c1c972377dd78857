#pragma once
/// \file analysis.h
/// Analyses of paper sec. 3.2: orientation, open edges as loops and segments split at corners,
/// external boundary versus internal holes, ridges from a dihedral angle (non-manifold edges are
/// ridges), corners, Menger curvature and in-tangent-plane normals at boundary nodes, and
/// multi-normals at ridge nodes.

#include <vector>

#include "geomesh/core/model.h"

namespace geomesh {

/// Parameters of the feature analysis.
struct FeatureParams {
    double ridge_angle_deg = 45.0;   ///< [0,180): an edge whose adjacent face normals turn by more
                                     ///< than this is a ridge; 0 disables dihedral ridges. On
                                     ///< a horizon, not next to a sliver (an angle under 5 deg:
                                     ///< its normal is noise, as in triangulated picks)
    double corner_angle_deg = 60.0;  ///< [0,180): a boundary or ridge node whose two curve edges
                                     ///< turn by more than this is a corner
};
void validate(const FeatureParams& params);

/// One closed loop of open edges of a surface, split into segments at corner nodes.
struct BoundaryLoop {
    int surface = -1;                       ///< index into Model::surfaces
    std::vector<HalfedgeHandle> halfedges;  ///< boundary halfedges in order (face-less side)
    std::vector<std::size_t> corners;       ///< positions in `halfedges` whose from-vertex is a
                                            ///< corner
    double length = 0.0;                    ///< [model units]
    bool is_external = false;  ///< outer boundary of its connected component, else an internal hole
};

/// Boundary loops of surface `s`, in a deterministic order; each connected component's loop of
/// largest projected area (on the component's mean plane) is the external one.
std::vector<BoundaryLoop> boundary_loops(const Model& model,
                                         int s,
                                         const FeatureParams& params = {});

/// Segments of a loop: runs of halfedges between consecutive corners (the whole loop when it
/// has no corner).
std::vector<std::vector<HalfedgeHandle>> loop_segments(const BoundaryLoop& loop);

/// Counts from detect_features().
struct FeatureReport {
    std::size_t boundary_edges = 0, ridge_edges = 0, non_manifold_edges = 0, shared_edges = 0;
    std::size_t corners = 0, ridge_vertices = 0;
};

/// Sets `e:flags` (boundary, ridge, curve) and `v:flags` (ridge, corner) on every surface:
/// boundary edges, dihedral ridges, every edge shared with another surface (curve, and ridge
/// when its fan has more than two faces), and corners.
FeatureReport detect_features(Model& model, const FeatureParams& params = {});

/// Menger curvature 1/R of the circle through a, b, c (0 for collinear points) [1/model units].
double menger_curvature(const Vec3& a, const Vec3& b, const Vec3& c);

/// Area-weighted vertex normal of `v` in surface `s`.
Vec3 vertex_normal(const Model& model, int s, VertexHandle v);

/// Normal at a boundary vertex in the surface's tangent plane, pointing out of the surface: the
/// length-weighted average of the outward in-plane normals of its two boundary edges.
Vec3 boundary_tangent_normal(const Model& model, int s, VertexHandle v);

/// Multi-normals at a vertex: the faces around `v` are split into sectors by feature edges
/// (ridge, curve or boundary); one area-weighted normal per sector, in rotation order.
std::vector<Vec3> multi_normals(const Model& model, int s, VertexHandle v);

/// Orientation check of one surface's triangles given as index triples (before they become an
/// OpenMesh mesh, which can only hold consistent ones).
struct OrientationResult {
    std::size_t components = 0;      ///< connected components (through shared edges)
    std::size_t flipped = 0;         ///< triangles reversed to agree with their component
    std::size_t non_orientable = 0;  ///< components that cannot be oriented (e.g. Moebius)
};
/// Orients `triangles` consistently per edge-connected component (the majority orientation of
/// each component is kept), visiting neighbours as in sec. 3.2. Edges with more than two
/// triangles do not propagate orientation.
OrientationResult orient_triangles(std::vector<std::array<int, 3>>& triangles);

}  // namespace geomesh

#pragma once
/// \file topology_ops.h
/// Topological operators on the model (paper sec. 4.2-4.5). An operator that touches a linked
/// node or a shared edge acts on every surface that holds it, in one call, so the model can
/// neither crack nor gain a T-junction; face properties (surface id, patch, region) and edge flags
/// are inherited by the children. Deleted elements stay until Model::garbage_collection().

#include <string>

#include "geomesh/core/model.h"

namespace geomesh {

/// Why an operator was refused (empty `reason` when allowed).
struct OpCheck {
    bool ok = true;
    std::string reason;
    explicit operator bool() const { return ok; }
};

/// Node id of vertex `v` of surface `s`.
int node_of(const Model& model, int s, VertexHandle v);

/// Splits the model edge held by edge `e` of surface `s` at `p`, in every surface that holds it.
/// \returns the node id of the new vertex.
int split_edge(Model& model, int s, EdgeHandle e, const Vec3& p);

/// Splits face `f` of surface `s` in three at `p` (an interior point). \returns the new node id.
int split_face(Model& model, int s, FaceHandle f, const Vec3& p);

/// Whether collapsing halfedge `h` of surface `s` (its from-node merges into its to-node) can be
/// applied to every surface holding it without changing the topology of the model.
OpCheck can_collapse(const Model& model, int s, HalfedgeHandle h);

/// Collapses halfedge `h` of surface `s`: the from-node disappears and the to-node moves to `p`,
/// in every surface that holds the edge. \pre can_collapse(model, s, h).
/// \throws InvalidInput when the collapse is not allowed.
void collapse_edge(Model& model, int s, HalfedgeHandle h, const Vec3& p);

/// Whether edge `e` of surface `s` can be flipped: interior to the surface, not shared, not a
/// ridge or locked, and the flipped edge does not already exist.
OpCheck can_flip(const Model& model, int s, EdgeHandle e);

/// Flips edge `e` of surface `s`. \pre can_flip(model, s, e). \throws InvalidInput otherwise.
void flip_edge(Model& model, int s, EdgeHandle e);

/// Moves node `node` to `p` in every surface that holds it.
void move_node(Model& model, int node, const Vec3& p);

}  // namespace geomesh

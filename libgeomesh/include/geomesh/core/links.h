#pragma once
/// \file links.h
/// The non-manifold edge-link layer (paper sec. 3.1 on OpenMesh). Every vertex of every surface
/// carries a global node id (`v:node`); vertices of different surfaces that are the same point of
/// the model share it. From those ids the layer knows every occurrence of a node, every edge held
/// by several surfaces, the full fan of faces around a non-manifold edge, and the curves.
/// The `v:node` properties are the truth; the layer is an index over them that topology_ops.h
/// keeps up to date and Model::rebuild_links() recomputes.

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "geomesh/core/mesh.h"

namespace geomesh {

class Model;

/// One occurrence of a node: a vertex of the surface at index `surface` in Model::surfaces.
struct NodeRef {
    int surface = -1;
    VertexHandle vertex;
    bool operator==(const NodeRef&) const = default;
};

/// One occurrence of a model edge in a surface.
struct EdgeRef {
    int surface = -1;
    EdgeHandle edge;
    bool operator==(const EdgeRef&) const = default;
};

/// A model edge by its two node ids, `a < b`.
struct NodePair {
    int a = -1, b = -1;
    static NodePair make(int u, int v) { return u < v ? NodePair{u, v} : NodePair{v, u}; }
    std::uint64_t key() const {
        return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
               static_cast<std::uint32_t>(b);
    }
    bool operator==(const NodePair&) const = default;
};

/// A curve of the link layer: a chain of edges held by the same set of surfaces.
struct Curve {
    std::vector<int> nodes;     ///< node ids in order; first == last when closed
    std::vector<int> surfaces;  ///< surface indices that hold every edge of the curve (sorted)
    bool closed = false;
    int fan = 0;  ///< number of faces around each edge of the curve
};

class LinkLayer {
public:
    /// Recomputes the index from the `v:node` properties of every surface.
    void rebuild(const Model& model);

    /// Number of node ids (0 .. node_count()-1; some may have no occurrence after collapses).
    std::size_t node_count() const { return nodes_.size(); }
    /// A fresh node id with no occurrence yet.
    int new_node();
    const std::vector<NodeRef>& occurrences(int node) const;
    /// True when the node occurs more than once (in several surfaces or duplicated in one).
    bool is_linked(int node) const { return occurrences(node).size() > 1; }

    /// Every occurrence of the edge (a, b) in any surface; empty when the edge is unknown.
    /// Only edges whose nodes are both linked are indexed, which is every shared edge.
    std::vector<EdgeRef> edge_occurrences(const Model& model, NodePair e) const;
    /// Number of faces around the model edge (a, b) over all surfaces.
    int fan_size(const Model& model, NodePair e) const;
    /// Edges held by several surfaces (or twice by one), with their occurrences.
    const std::unordered_map<std::uint64_t, std::vector<EdgeRef>>& shared_edges() const {
        return shared_;
    }

    /// Edges with more than two faces around them.
    std::vector<NodePair> non_manifold_edges(const Model& model) const;
    /// Shared edges chained into curves; split where the set of surfaces changes or where more
    /// than two shared edges meet (deterministic order).
    std::vector<Curve> curves(const Model& model) const;

    // Incremental maintenance, used by topology_ops.
    void add_occurrence(int node, NodeRef ref);
    void remove_occurrence(int node, NodeRef ref);
    void add_edge_occurrence(NodePair e, EdgeRef ref);
    void remove_edge_occurrence(NodePair e, EdgeRef ref);

private:
    std::vector<std::vector<NodeRef>> nodes_;
    std::unordered_map<std::uint64_t, std::vector<EdgeRef>> shared_;
};

}  // namespace geomesh

#include "geomesh/core/topology_ops.h"

#include <algorithm>
#include <set>

#include "geomesh/core/error.h"

namespace geomesh {

namespace {

Surface& surf_at(Model& m, int s) { return m.surfaces[static_cast<std::size_t>(s)]; }
const Surface& surf_at(const Model& m, int s) { return m.surfaces[static_cast<std::size_t>(s)]; }

int vnode(const Surface& s, VertexHandle v) { return s.mesh.property(s.prop.node, v); }

NodePair edge_pair(const Surface& s, EdgeHandle e) {
    auto h = s.mesh.halfedge_handle(e, 0);
    return NodePair::make(vnode(s, s.mesh.from_vertex_handle(h)),
                          vnode(s, s.mesh.to_vertex_handle(h)));
}

// Outgoing halfedge of `v` (in surface s) whose to-vertex has node `to`; invalid if none.
HalfedgeHandle halfedge_to(const Surface& s, VertexHandle v, int to) {
    for (auto h : s.mesh.voh_range(v)) {
        if (vnode(s, h.to()) == to) {
            return h;
        }
    }
    return HalfedgeHandle();
}

// Recomputes the shared-edge index for every model edge incident to `node`, and drops the
// listed stale pairs.
void reindex_node_edges(Model& model, int node, const std::vector<NodePair>& stale) {
    for (const NodePair& p : stale) {
        for (const EdgeRef& r : model.links.edge_occurrences(model, p)) {
            model.links.remove_edge_occurrence(p, r);
        }
    }
    std::map<std::uint64_t, std::vector<EdgeRef>> around;
    for (const NodeRef& r : model.links.occurrences(node)) {
        const Surface& s = surf_at(model, r.surface);
        for (auto h : s.mesh.voh_range(r.vertex)) {
            const NodePair p = NodePair::make(node, vnode(s, h.to()));
            around[p.key()].push_back(EdgeRef{r.surface, h.edge()});
        }
    }
    for (auto& [key, refs] : around) {
        const NodePair p{static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu)};
        for (const EdgeRef& r : model.links.edge_occurrences(model, p)) {
            model.links.remove_edge_occurrence(p, r);
        }
        if (refs.size() > 1) {
            for (const EdgeRef& r : refs) {
                model.links.add_edge_occurrence(p, r);
            }
        }
    }
}

void init_vertex(
    Surface& s, VertexHandle v, int node, double spacing, double curvature, std::uint8_t flags) {
    s.mesh.property(s.prop.node, v) = node;
    s.mesh.property(s.prop.spacing, v) = spacing;
    s.mesh.property(s.prop.curvature, v) = curvature;
    s.mesh.property(s.prop.vertex_flags, v) = flags;
}

}  // namespace

int node_of(const Model& model, int s, VertexHandle v) { return vnode(surf_at(model, s), v); }

int split_edge(Model& model, int s, EdgeHandle e, const Vec3& p) {
    const Surface& s0 = surf_at(model, s);
    const NodePair pair = edge_pair(s0, e);
    std::vector<EdgeRef> refs = model.links.edge_occurrences(model, pair);
    if (refs.empty()) {
        refs.push_back(EdgeRef{s, e});
    }
    const int node = model.links.new_node();
    for (const EdgeRef& r : refs) {
        Surface& surf = surf_at(model, r.surface);
        TriMesh& m = surf.mesh;
        auto h = m.halfedge_handle(r.edge, 0);
        const VertexHandle va = m.from_vertex_handle(h), vb = m.to_vertex_handle(h);
        const std::uint8_t eflags = m.property(surf.prop.edge_flags, r.edge);
        const VertexHandle v = m.add_vertex(p);
        const std::uint8_t vflags =
            (eflags & (kEdgeRidge | kEdgeCurve | kEdgeBoundary)) ? kVertexRidge : 0;
        init_vertex(
            surf, v, node,
            0.5 * (m.property(surf.prop.spacing, va) + m.property(surf.prop.spacing, vb)),
            0.5 * (m.property(surf.prop.curvature, va) + m.property(surf.prop.curvature, vb)),
            vflags);
        m.split_edge_copy(r.edge, v);
        // The halves keep the edge's flags; the new edges across the faces start clean.
        for (auto g : m.voh_range(v)) {
            const VertexHandle w = g.to();
            const bool half = w == va || w == vb;
            m.property(surf.prop.edge_flags, g.edge()) = half ? eflags : 0;
            if (!half) {
                m.property(surf.prop.curve, g.edge()) = 0;
            }
        }
        for (auto& attr : surf.vertex_attributes) {
            auto ah = surf.find_attribute(attr);
            m.property(ah, v) = 0.5 * (m.property(ah, va) + m.property(ah, vb));
        }
        model.links.add_occurrence(node, NodeRef{r.surface, v});
    }
    if (refs.size() > 1) {
        reindex_node_edges(model, node, {pair});
    }
    return node;
}

int split_face(Model& model, int s, FaceHandle f, const Vec3& p) {
    Surface& surf = surf_at(model, s);
    TriMesh& m = surf.mesh;
    const int node = model.links.new_node();
    double spacing = 0.0, curvature = 0.0;
    std::vector<VertexHandle> corners;
    for (auto v : m.fv_range(f)) {
        corners.push_back(v);
        spacing += m.property(surf.prop.spacing, v) / 3.0;
        curvature += m.property(surf.prop.curvature, v) / 3.0;
    }
    const VertexHandle v = m.add_vertex(p);
    init_vertex(surf, v, node, spacing, curvature, 0);
    m.split_copy(f, v);
    for (auto g : m.voh_range(v)) {
        m.property(surf.prop.edge_flags, g.edge()) = 0;
        m.property(surf.prop.curve, g.edge()) = 0;
    }
    for (auto& attr : surf.vertex_attributes) {
        auto ah = surf.find_attribute(attr);
        double sum = 0.0;
        for (VertexHandle c : corners) {
            sum += m.property(ah, c) / 3.0;
        }
        m.property(ah, v) = sum;
    }
    model.links.add_occurrence(node, NodeRef{s, v});
    return node;
}

OpCheck can_collapse(const Model& model, int s, HalfedgeHandle h) {
    const Surface& s0 = surf_at(model, s);
    const int from = vnode(s0, s0.mesh.from_vertex_handle(h));
    const int to = vnode(s0, s0.mesh.to_vertex_handle(h));
    if (s0.mesh.property(s0.prop.edge_flags, s0.mesh.edge_handle(h)) & kEdgeLocked) {
        return {false, "edge is locked"};
    }
    for (const NodeRef& r : model.links.occurrences(from)) {
        const Surface& surf = surf_at(model, r.surface);
        const HalfedgeHandle g = halfedge_to(surf, r.vertex, to);
        if (!g.is_valid()) {
            return {false, "node " + std::to_string(from) + " is also on surface '" + surf.name +
                               "', which does not hold the edge"};
        }
        if (!const_cast<TriMesh&>(surf.mesh).is_collapse_ok(g)) {
            return {false, "collapse would change the topology of surface '" + surf.name + "'"};
        }
        if (surf.mesh.property(surf.prop.vertex_flags, r.vertex) & kVertexLocked) {
            return {false, "node " + std::to_string(from) + " is locked"};
        }
    }
    return {};
}

void collapse_edge(Model& model, int s, HalfedgeHandle h, const Vec3& p) {
    const OpCheck ok = can_collapse(model, s, h);
    if (!ok) {
        throw InvalidInput("collapse refused: " + ok.reason);
    }
    const Surface& s0 = surf_at(model, s);
    const int from = vnode(s0, s0.mesh.from_vertex_handle(h));
    const int to = vnode(s0, s0.mesh.to_vertex_handle(h));
    std::vector<NodeRef> refs = model.links.occurrences(from);
    std::vector<NodePair> stale;
    for (const NodeRef& r : refs) {
        const Surface& surf = surf_at(model, r.surface);
        for (auto g : surf.mesh.voh_range(r.vertex)) {
            stale.push_back(NodePair::make(from, vnode(surf, g.to())));
        }
    }
    std::sort(stale.begin(), stale.end(),
              [](const NodePair& a, const NodePair& b) { return a.key() < b.key(); });
    stale.erase(std::unique(stale.begin(), stale.end()), stale.end());
    // Drop the stale pairs from the index while the handles are still alive.
    for (const NodePair& pr : stale) {
        for (const EdgeRef& r : model.links.edge_occurrences(model, pr)) {
            model.links.remove_edge_occurrence(pr, r);
        }
    }
    for (const NodeRef& r : refs) {
        Surface& surf = surf_at(model, r.surface);
        const HalfedgeHandle g = halfedge_to(surf, r.vertex, to);
        surf.mesh.collapse(g);
        model.links.remove_occurrence(from, r);
    }
    move_node(model, to, p);
    reindex_node_edges(model, to, {});
}

OpCheck can_flip(const Model& model, int s, EdgeHandle e) {
    const Surface& surf = surf_at(model, s);
    const TriMesh& m = surf.mesh;
    if (m.is_boundary(e)) {
        return {false, "boundary edge"};
    }
    if (m.property(surf.prop.edge_flags, e) & (kEdgeRidge | kEdgeCurve | kEdgeLocked)) {
        return {false, "feature edge"};
    }
    const NodePair p = edge_pair(surf, e);
    if (model.links.shared_edges().count(p.key())) {
        return {false, "edge shared with another surface"};
    }
    if (!m.is_flip_ok(e)) {
        return {false, "flip would create an existing edge"};
    }
    auto h = m.halfedge_handle(e, 0);
    const int c = vnode(surf, m.to_vertex_handle(m.next_halfedge_handle(h)));
    const int d =
        vnode(surf, m.to_vertex_handle(m.next_halfedge_handle(m.opposite_halfedge_handle(h))));
    if (c == d) {
        return {false, "opposite vertices are the same node"};
    }
    if (model.links.is_linked(c) && model.links.is_linked(d) &&
        !model.links.edge_occurrences(model, NodePair::make(c, d)).empty()) {
        return {false, "flipped edge exists in another surface"};
    }
    return {};
}

void flip_edge(Model& model, int s, EdgeHandle e) {
    const OpCheck ok = can_flip(model, s, e);
    if (!ok) {
        throw InvalidInput("flip refused: " + ok.reason);
    }
    surf_at(model, s).mesh.flip(e);
}

void move_node(Model& model, int node, const Vec3& p) {
    for (const NodeRef& r : model.links.occurrences(node)) {
        surf_at(model, r.surface).mesh.set_point(r.vertex, p);
    }
}

}  // namespace geomesh

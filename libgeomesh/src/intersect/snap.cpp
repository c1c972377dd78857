// Snapping of near contacts before the exact intersection (see snap.h). Distances are measured
// in doubles against a tolerance (that is what a near contact is); whether a change is allowed
// is decided by checks: the faces it makes must not be degenerate (exact), must not turn over
// (against the old normal, in doubles), and must not meet any other face of their surface
// (triangles_meet, exact). Nodes shared with other surfaces are never moved.

#include "intersect/snap.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/core/topology_ops.h"
#include "geomesh/quality.h"

namespace geomesh::detail {
namespace {

constexpr int kNewNode = -2;  ///< node id of a vertex that a split would create

/// A face as it would be after an operation.
struct Tri {
    std::array<Vec3, 3> p;
    std::array<int, 3> n;
};

/// The faces of one surface in a dynamic box index.
class FaceSearch {
public:
    FaceSearch(const Surface& s, double tol) : s_(s), index_(cell_size(s, tol)) {
        for (auto f : s.mesh.faces()) index_.insert(std::uint64_t(f.idx()), face_box(s.mesh, f));
    }
    /// Re-indexes the faces around `v` (after a split or a move).
    void refresh(VertexHandle v) {
        for (auto f : s_.mesh.vf_range(v)) {
            const std::uint64_t id = std::uint64_t(f.idx());
            if (index_.contains(id)) {
                index_.update(id, face_box(s_.mesh, f));
            } else {
                index_.insert(id, face_box(s_.mesh, f));
            }
        }
    }
    std::vector<FaceHandle> near(const Box3& b) const {
        std::vector<FaceHandle> out;
        for (std::uint64_t id : index_.query(b)) out.push_back(FaceHandle(int(id)));
        return out;
    }

private:
    static double cell_size(const Surface& s, double tol) {
        double l = 0.0;
        for (auto e : s.mesh.edges()) l += s.mesh.calc_edge_length(e);
        return std::max(l / double(std::max<std::size_t>(s.mesh.n_edges(), 1)), 10.0 * tol);
    }
    const Surface& s_;
    BoxIndex index_;
};

Tri face_tri(const Surface& s, FaceHandle f) {
    Tri t;
    int k = 0;
    for (auto v : s.mesh.fv_range(f)) {
        t.p[k] = s.mesh.point(v);
        t.n[k++] = s.mesh.property(s.prop.node, v);
    }
    return t;
}

Vec3 normal(const Tri& t) { return (t.p[1] - t.p[0]) % (t.p[2] - t.p[0]); }

/// Whether the faces `made`, replacing `replaced` (whose normals they must keep), are sound:
/// not degenerate, not turned over, meeting no other face of surface `s`.
bool fits(const Surface& s,
          const FaceSearch& search,
          const std::vector<Tri>& made,
          const std::vector<FaceHandle>& replaced,
          const std::vector<Vec3>& old_normals) {
    for (std::size_t i = 0; i < made.size(); ++i) {
        const Tri& t = made[i];
        if (collinear(t.p[0], t.p[1], t.p[2])) return false;
        if ((normal(t) | old_normals[i]) <= 0.0) return false;
        Box3 b;
        for (const Vec3& x : t.p) b.extend(x);
        for (FaceHandle g : search.near(b)) {
            if (std::find(replaced.begin(), replaced.end(), g) != replaced.end()) continue;
            const Tri o = face_tri(s, g);
            if (triangles_meet(t.p, t.n, o.p, o.n)) return false;
        }
        // Among themselves (they share the new vertex and edges; only folds show).
        for (std::size_t j = i + 1; j < made.size(); ++j) {
            if (triangles_meet(t.p, t.n, made[j].p, made[j].n)) return false;
        }
    }
    return true;
}

/// The faces around vertex `v` with `v` at `x`.
bool can_move(const Surface& s, const FaceSearch& search, VertexHandle v, const Vec3& x) {
    std::vector<Tri> made;
    std::vector<FaceHandle> replaced;
    std::vector<Vec3> normals;
    const int node = s.mesh.property(s.prop.node, v);
    for (auto f : s.mesh.vf_range(v)) {
        Tri t = face_tri(s, f);
        normals.push_back(normal(t));
        for (int k = 0; k < 3; ++k) {
            if (t.n[k] == node) t.p[k] = x;
        }
        made.push_back(t);
        replaced.push_back(f);
    }
    return fits(s, search, made, replaced, normals);
}

/// Face `f` split at `x` into three.
bool can_split_face(const Surface& s, const FaceSearch& search, FaceHandle f, const Vec3& x) {
    const Tri t = face_tri(s, f);
    std::vector<Tri> made;
    for (int k = 0; k < 3; ++k) {
        made.push_back({{t.p[k], t.p[(k + 1) % 3], x}, {t.n[k], t.n[(k + 1) % 3], kNewNode}});
    }
    return fits(s, search, made, {f}, std::vector<Vec3>(3, normal(t)));
}

/// The faces on halfedge `h`'s edge split at `x`.
bool can_split_edge(const Surface& s, const FaceSearch& search, HalfedgeHandle h, const Vec3& x) {
    const TriMesh& m = s.mesh;
    std::vector<Tri> made;
    std::vector<FaceHandle> replaced;
    std::vector<Vec3> normals;
    for (HalfedgeHandle g : {h, m.opposite_halfedge_handle(h)}) {
        if (m.is_boundary(g)) continue;
        const VertexHandle a = m.from_vertex_handle(g), b = m.to_vertex_handle(g);
        const VertexHandle c = m.to_vertex_handle(m.next_halfedge_handle(g));
        auto node = [&](VertexHandle v) { return m.property(s.prop.node, v); };
        const Tri old = face_tri(s, m.face_handle(g));
        made.push_back({{m.point(a), x, m.point(c)}, {node(a), kNewNode, node(c)}});
        made.push_back({{x, m.point(b), m.point(c)}, {kNewNode, node(b), node(c)}});
        normals.push_back(normal(old));
        normals.push_back(normal(old));
        replaced.push_back(m.face_handle(g));
    }
    return fits(s, search, made, replaced, normals);
}

/// Closest points of segments (p0, p1) and (q0, q1): parameters (s, t) in [0, 1]
/// (Ericson 5.1.9).
std::pair<double, double> closest_on_segments(const Vec3& p0,
                                              const Vec3& p1,
                                              const Vec3& q0,
                                              const Vec3& q1) {
    const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
    const double a = d1 | d1, e = d2 | d2, f = d2 | r;
    if (a <= 0.0 || e <= 0.0) return {0.0, 0.0};
    const double c = d1 | r, b = d1 | d2, denom = a * e - b * b;
    double sp = denom > 0.0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
    double tp = (b * sp + f) / e;
    if (tp < 0.0) {
        tp = 0.0;
        sp = std::clamp(-c / a, 0.0, 1.0);
    } else if (tp > 1.0) {
        tp = 1.0;
        sp = std::clamp((b - c) / a, 0.0, 1.0);
    }
    return {sp, tp};
}

/// Every vertex of `src` within `tol` of `dst` (and not exactly on one of its vertices) becomes a
/// vertex of both: moved onto the nearest vertex of `dst`, or inserted into the nearest edge or
/// face of `dst` where `dst` already is (and moved there, unless it lies on it exactly).
std::size_t snap_vertices(Model& model, int src, int dst, double tol) {
    Surface& t = model.surfaces[dst];
    FaceSearch dst_faces(t, tol);
    FaceSearch src_faces(model.surfaces[src], tol);
    std::size_t snapped = 0;
    const std::size_t nv = model.surfaces[src].mesh.n_vertices();
    for (std::size_t vi = 0; vi < nv; ++vi) {
        Surface& s = model.surfaces[src];
        const VertexHandle v{int(vi)};
        const Vec3 p = s.mesh.point(v);
        Box3 q;
        q.extend(p);
        q.inflate(tol);
        double best_v = tol, best_e = tol, best_f = tol;
        VertexHandle near_v;
        HalfedgeHandle near_e;
        FaceHandle near_f;
        Vec3 on_edge(0, 0, 0), on_face(0, 0, 0);
        bool exact = false;
        for (FaceHandle f : dst_faces.near(q)) {
            std::array<VertexHandle, 3> c;
            int k = 0;
            for (auto u : t.mesh.fv_range(f)) c[k++] = u;
            const Vec3 pc[3] = {t.mesh.point(c[0]), t.mesh.point(c[1]), t.mesh.point(c[2])};
            for (int j = 0; j < 3; ++j) {
                const double d = (pc[j] - p).norm();
                if (d == 0.0) exact = true;
                if (d <= best_v) {
                    best_v = d;
                    near_v = c[j];
                }
                const Vec3 ab = pc[(j + 1) % 3] - pc[j];
                const double l2 = ab.sqrnorm();
                const double u = l2 > 0.0 ? ((p - pc[j]) | ab) / l2 : 0.0;
                if (!(u > 0.0 && u < 1.0)) continue;
                const double de = (pc[j] + ab * u - p).norm();
                if (de <= best_e) {
                    best_e = de;
                    near_e = t.mesh.find_halfedge(c[j], c[(j + 1) % 3]);
                    on_edge = pc[j] + ab * u;
                }
            }
            const auto [x, feature] = closest_on_triangle(p, pc[0], pc[1], pc[2]);
            const double df = (x - p).norm();
            if (feature == 6 && df <= best_f) {
                best_f = df;
                near_f = f;
                on_face = x;
            }
        }
        if (exact) continue;
        const int node = s.mesh.property(s.prop.node, v);
        // A node held by several surfaces would move in all of them, and the checks below look
        // at this one only: such a node may become a vertex of `dst` where it is, not move.
        // A face of the domain is an exact plane: its nodes stay where they are (moved by a
        // rounding error, they would bend it, and the curves on it, rounded back to doubles,
        // would cross it); the other surface takes the node where it is instead.
        const bool movable = !model.links.is_linked(node) && s.kind != SurfaceKind::boundary;
        bool done = false;
        if (near_v.is_valid() && movable) {
            const Vec3 x = t.mesh.point(near_v);
            if (can_move(s, src_faces, v, x)) {
                move_node(model, node, x);
                src_faces.refresh(v);
                done = true;
            }
        } else if (near_v.is_valid()) {
            const int other = t.mesh.property(t.prop.node, near_v);
            if (!model.links.is_linked(other) && t.kind != SurfaceKind::boundary &&
                can_move(t, dst_faces, near_v, p)) {
                move_node(model, other, p);
                dst_faces.refresh(near_v);
                done = true;
            }
        }
        if (!done && near_e.is_valid()) {
            const Vec3 a = t.mesh.point(t.mesh.from_vertex_handle(near_e));
            const Vec3 b = t.mesh.point(t.mesh.to_vertex_handle(near_e));
            const Vec3 x = collinear(a, b, p) || !movable ? p : on_edge;
            if ((x == p || movable) && can_split_edge(t, dst_faces, near_e, x) &&
                (x == p || can_move(s, src_faces, v, x))) {
                split_edge(model, dst, t.mesh.edge_handle(near_e), x);
                dst_faces.refresh(VertexHandle(int(t.mesh.n_vertices()) - 1));
                if (x != p) {
                    move_node(model, node, x);
                    src_faces.refresh(v);
                }
                done = true;
            }
        }
        if (!done && near_f.is_valid()) {
            auto it = t.mesh.cfv_iter(near_f);
            const Vec3 a = t.mesh.point(*it), b = t.mesh.point(*++it), c = t.mesh.point(*++it);
            const Vec3 x = orientation(a, b, c, p) == 0 || !movable ? p : on_face;
            if ((x == p || movable) && can_split_face(t, dst_faces, near_f, x) &&
                (x == p || can_move(s, src_faces, v, x))) {
                split_face(model, dst, near_f, x);
                dst_faces.refresh(VertexHandle(int(t.mesh.n_vertices()) - 1));
                if (x != p) {
                    move_node(model, node, x);
                    src_faces.refresh(v);
                }
                done = true;
            }
        }
        snapped += done ? 1 : 0;
    }
    return snapped;
}

/// Skew edges of `src` and `dst` passing within `tol` of each other (surfaces touching along a
/// line a few rounding errors apart, with no vertex near the other surface): both are split at
/// the closest point of the `dst` edge. Edges in one plane cross exactly or not at all: that is
/// the exact corefinement's work; nearly parallel edges are left to vertex snapping.
std::size_t split_near_crossings(Model& model, int src, int dst, double tol) {
    Surface& t = model.surfaces[dst];
    FaceSearch dst_faces(t, tol);
    FaceSearch src_faces(model.surfaces[src], tol);
    std::size_t split = 0;
    // Each split may expose new near misses; the work is bounded all the same.
    const std::size_t budget = 2 * (model.surfaces[src].mesh.n_edges() + t.mesh.n_edges());
    for (std::size_t ei = 0; ei < model.surfaces[src].mesh.n_edges() && split < budget; ++ei) {
        Surface& s = model.surfaces[src];
        const EdgeHandle e{int(ei)};
        const HalfedgeHandle he = s.mesh.halfedge_handle(e, 0);
        const Vec3 p0 = s.mesh.point(s.mesh.from_vertex_handle(he));
        const Vec3 p1 = s.mesh.point(s.mesh.to_vertex_handle(he));
        Box3 q;
        q.extend(p0);
        q.extend(p1);
        q.inflate(tol);
        double best = tol;
        HalfedgeHandle near_g;
        Vec3 at(0, 0, 0);
        for (FaceHandle f : dst_faces.near(q)) {
            for (auto h : t.mesh.fh_range(f)) {
                const Vec3 q0 = t.mesh.point(t.mesh.from_vertex_handle(h));
                const Vec3 q1 = t.mesh.point(t.mesh.to_vertex_handle(h));
                // Nearly parallel edges overlap rather than cross: their ends are near the other
                // edge, which vertex snapping handles (splitting them here would cascade).
                const Vec3 d1 = p1 - p0, d2 = q1 - q0;
                if ((d1 % d2).norm() < 0.1 * d1.norm() * d2.norm()) continue;
                if (orientation(p0, p1, q0, q1) == 0) continue;
                const auto [sp, tp] = closest_on_segments(p0, p1, q0, q1);
                const Vec3 x = p0 + (p1 - p0) * sp, y = q0 + (q1 - q0) * tp;
                const double d = (x - y).norm();
                if (d > best) continue;
                // Near an end, vertex snapping is the right tool (or already done).
                if (std::min({(y - p0).norm(), (y - p1).norm(), (y - q0).norm(),
                              (y - q1).norm()}) <= tol) {
                    continue;
                }
                best = d;
                near_g = h;
                at = y;
            }
        }
        if (!near_g.is_valid()) continue;
        // An edge held by other surfaces too would bend in all of them: left alone.
        const NodePair key =
            NodePair::make(s.mesh.property(s.prop.node, s.mesh.from_vertex_handle(he)),
                           s.mesh.property(s.prop.node, s.mesh.to_vertex_handle(he)));
        if (model.links.edge_occurrences(model, key).size() > 1) continue;
        if (!can_split_edge(t, dst_faces, near_g, at) || !can_split_edge(s, src_faces, he, at)) {
            continue;
        }
        split_edge(model, dst, t.mesh.edge_handle(near_g), at);
        dst_faces.refresh(VertexHandle(int(t.mesh.n_vertices()) - 1));
        split_edge(model, src, e, at);
        src_faces.refresh(VertexHandle(int(s.mesh.n_vertices()) - 1));
        ++split;
    }
    return split;
}

Box3 surface_box(const Surface& s) {
    Box3 b;
    for (auto v : s.mesh.vertices()) b.extend(s.mesh.point(v));
    return b;
}

}  // namespace

double bounding_diagonal(const Model& model) {
    Box3 b;
    for (const Surface& s : model.surfaces) b.extend(surface_box(s));
    return b.empty() ? 0.0 : b.diagonal();
}

std::size_t snap_surfaces(Model& model, const std::vector<std::size_t>& order, double tol) {
    std::size_t snapped = 0;
    model.rebuild_links();
    for (std::size_t k = 1; k < order.size(); ++k) {
        for (std::size_t i = 0; i < k; ++i) {
            const int a = int(order[k]), b = int(order[i]);
            Box3 ba = surface_box(model.surfaces[a]);
            ba.inflate(tol);
            if (!ba.overlaps(surface_box(model.surfaces[b]))) continue;
            snapped += snap_vertices(model, a, b, tol);
            snapped += snap_vertices(model, b, a, tol);
            // Crossing edges only when they nearly touch (rounding errors, not millimetres):
            // a real crossing is the exact corefinement's to resolve.
            snapped += split_near_crossings(model, a, b, 1e-3 * tol);
        }
    }
    return snapped;
}

}  // namespace geomesh::detail

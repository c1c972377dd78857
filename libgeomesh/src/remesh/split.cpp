// Edge splits (Algorithm 3, the refinement): the longest edges first, at the projected mid-point.

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "geomesh/core/analysis.h"
#include "geomesh/core/checks.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/topology_ops.h"
#include "remesh/remesher.h"

namespace geomesh::remesh_detail {

Vec3 Remesher::project_split(int s, EdgeHandle e, const Vec3& p, double radius) {
    const int c = curve(s, e);
    return c > 0 ? ref_->onto_curve(c, p, radius) : ref_->onto_surface(s, p);
}

void Remesher::split_pass() {
    using Item = std::tuple<double, int, int>;  // normalised length, surface, edge
    std::priority_queue<Item> queue;
    for_each_edge([&](int s, EdgeHandle e) {
        const double l = nlen(s, e);
        if (l > kHi) queue.emplace(l, s, e.idx());
    });
    // No new face poorer than both kPoorAngle and most of the face it replaces.
    const ShapeCheck keeps_angles = [this](int, const std::array<Vec3, 3>& t,
                                           const std::array<Vec3, 3>& old) {
        const double before = min_angle_deg(old[0], old[1], old[2]);
        if (min_angle_deg(t[0], t[1], t[2]) >= std::min(kSplitKeepsAngle * before, kPoorAngle)) {
            return true;
        }
        ++rep_.refused_splits_by_angle;
        return false;
    };
    std::size_t guard = 0;
    while (!queue.empty() && guard++ < 20'000'000) {
        auto [l0, s, ei] = queue.top();
        queue.pop();
        const EdgeHandle e(ei);
        TriMesh& mesh = S(s).mesh;
        if (mesh.status(e).deleted()) continue;
        const double l = nlen(s, e);
        if (l <= kHi) continue;
        if (std::abs(l - l0) > 1e-12 * l0) {  // the edge changed since it was queued
            queue.emplace(l, s, ei);
            continue;
        }
        auto h = mesh.halfedge_handle(e, 0);
        const Vec3 a = mesh.point(mesh.from_vertex_handle(h)),
                   b = mesh.point(mesh.to_vertex_handle(h));
        const Vec3 mid = 0.5 * (a + b);
        Vec3 p = project_split(s, e, mid, 0.5 * (a - b).norm());
        if ((p - mid).norm() > 0.25 * (a - b).norm()) p = mid;  // projection went astray
        staged_.clear();
        if (p != mid && !split_allowed(s, e, p, 0.0, keeps_angles)) p = mid;
        // The mid-point keeps the geometry and every distance bound, but the new node and
        // the centroids of the halves must still be close to the input; and the rounded
        // mid-point may lie off the edge by a rounding error, so it is checked too.
        if (p == mid && !split_allowed(s, e, p, 0.0, keeps_angles)) continue;
        const int nd = split_edge(m_, s, e, p);
        commit_bounds();
        ++rep_.splits;
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            const TriMesh& mm = S(r.surface).mesh;
            for (auto f : mm.vf_range(r.vertex)) store(r.surface, f);
            for (auto g : mm.voh_range(r.vertex)) {
                const double lg = nlen(r.surface, g.edge());
                if (lg > kHi) queue.emplace(lg, r.surface, g.edge().idx());
            }
        }
        audit("split", {nd});
    }
}

bool Remesher::split_allowed(
    int s, EdgeHandle e, const Vec3& p, double tol_floor, const ShapeCheck& shape) {
    const TriMesh& mesh = S(s).mesh;
    auto h = mesh.halfedge_handle(e, 0);
    const int na = node(s, mesh.from_vertex_handle(h)), nb = node(s, mesh.to_vertex_handle(h));
    constexpr int kNewNode = -1;  // no node has this id
    std::vector<std::array<Vec3, 3>> old_tris, new_tris;
    std::vector<std::array<int, 3>> new_nodes, old_nodes;
    std::vector<int> old_surface, new_surface;
    std::vector<std::uint64_t> replaced;
    double hh = 0.0;
    for (const NodeRef& r : m_.links.occurrences(na)) {
        const TriMesh& mm = S(r.surface).mesh;
        hh = std::max(hh, spacing(r.surface, r.vertex));
        for (auto f : mm.vf_range(r.vertex)) {
            std::array<Vec3, 3> o;
            std::array<int, 3> nn;
            int k = 0;
            for (auto v : mm.fv_range(f)) {
                o[static_cast<std::size_t>(k)] = mm.point(v);
                nn[static_cast<std::size_t>(k++)] = node(r.surface, v);
            }
            if (std::find(nn.begin(), nn.end(), nb) == nn.end()) continue;
            old_tris.push_back(o);
            old_nodes.push_back(nn);
            old_surface.push_back(r.surface);
            replaced.push_back(face_key(r.surface, f));
            for (int drop : {na, nb}) {
                std::array<Vec3, 3> t = o;
                std::array<int, 3> tn = nn;
                for (int i = 0; i < 3; ++i) {
                    if (nn[static_cast<std::size_t>(i)] == drop) {
                        t[static_cast<std::size_t>(i)] = p;
                        tn[static_cast<std::size_t>(i)] = kNewNode;
                    }
                }
                new_tris.push_back(t);
                new_nodes.push_back(tn);
                new_surface.push_back(r.surface);
            }
        }
    }
    if (shape) {
        for (std::size_t i = 0; i < new_tris.size(); ++i) {  // two new faces per old one
            if (!shape(new_surface[i], new_tris[i], old_tris[i / 2])) return false;
        }
    }
    std::sort(replaced.begin(), replaced.end());
    const Vec3 mid =
        0.5 * (mesh.point(mesh.from_vertex_handle(h)) + mesh.point(mesh.to_vertex_handle(h)));
    const double tol = std::max(deviation_tolerance(hh), tol_floor);
    if (p_.max_deviation_rel > 0.0 && !ref_->near_surface(s, p, tol)) {
        ++rep_.refused_by_deviation;
        return false;
    }
    return change_allowed(tol_floor > 0.0 ? "certify" : "split", old_tris, old_nodes, old_surface,
                          new_tris, new_nodes, new_surface, replaced, tol, (p - mid).norm(),
                          {{kNewNode, na}, {kNewNode, nb}});
}

}  // namespace geomesh::remesh_detail

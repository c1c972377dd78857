// Edge collapses (Algorithm 3, the coarsening): candidate positions, the fan after each, the best
// one kept.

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

std::vector<std::pair<int, FaceHandle>> Remesher::faces_around(int a, int b) {
    std::vector<std::pair<int, FaceHandle>> out;
    for (int nd : {a, b}) {
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            for (auto f : S(r.surface).mesh.vf_range(r.vertex)) {
                const std::pair<int, FaceHandle> x(r.surface, f);
                // A fan is small: a linear search beats a set.
                if (std::find(out.begin(), out.end(), x) == out.end()) out.push_back(x);
            }
        }
    }
    return out;
}

double Remesher::evaluate_collapse(
    int a, int b, const Vec3& pos, double h_target, bool with_intersections) {
    double worst = 180.0, worst_old = 180.0;
    const auto faces = faces_around(a, b);
    // Buffers kept between calls (no allocation per candidate).
    auto& [new_tris, old_tris, new_nodes, old_nodes, new_surface, old_surface] = fan_;
    new_tris.clear();
    old_tris.clear();
    new_nodes.clear();
    old_nodes.clear();
    new_surface.clear();
    old_surface.clear();
    for (const auto& [s, f] : faces) {
        const TriMesh& mesh = S(s).mesh;
        old_surface.push_back(s);
        std::array<Vec3, 3> q, o;
        std::array<int, 3> nn, on;
        int k = 0, hits = 0;
        for (auto v : mesh.fv_range(f)) {
            const int n = node(s, v);
            o[static_cast<std::size_t>(k)] = mesh.point(v);
            on[static_cast<std::size_t>(k)] = n;
            if (n == a || n == b) {
                q[static_cast<std::size_t>(k)] = pos;
                nn[static_cast<std::size_t>(k)] = b;
                ++hits;
            } else {
                q[static_cast<std::size_t>(k)] = mesh.point(v);
                nn[static_cast<std::size_t>(k)] = n;
            }
            ++k;
        }
        old_tris.push_back(o);
        old_nodes.push_back(on);
        worst_old = std::min(worst_old, min_angle_deg(o[0], o[1], o[2]));
        if (hits >= 2) continue;  // the face disappears
        const Vec3 n_old = unit_normal(o[0], o[1], o[2]);
        const Vec3 n_new = unit_normal(q[0], q[1], q[2]);
        if (n_new.sqrnorm() == 0.0 || OpenMesh::dot(n_old, n_new) < cos_normal_) return -1.0;
        for (int i = 0; i < 3; ++i) {
            if (nn[static_cast<std::size_t>(i)] == b) {
                for (int j = 0; j < 3; ++j) {
                    if (j != i &&
                        (q[static_cast<std::size_t>(j)] - pos).norm() > kCollapseLong * h_target)
                        return -1.0;
                }
            }
        }
        worst = std::min(worst, min_angle_deg(q[0], q[1], q[2]));
        new_tris.push_back(q);
        new_nodes.push_back(nn);
        new_surface.push_back(s);
    }
    // No sliver where there was none: a collapse may leave a poor triangle only where the
    // neighbourhood already had one as poor.
    if (worst < 1e-3 || worst < std::min(worst_old, kPoorAngle)) return -1.0;
    // After the proof (relax_mends): no face below the band of angles where there was none.
    if (prove_changes_ && worst < std::min(worst_old, 30.0)) return -1.0;
    if (!with_intersections) return worst;
    std::vector<std::uint64_t> replaced;
    for (const auto& [fs, f] : faces) replaced.push_back(face_key(fs, f));
    std::sort(replaced.begin(), replaced.end());
    if (!change_allowed("collapse", old_tris, old_nodes, old_surface, new_tris, new_nodes,
                        new_surface, replaced, deviation_tolerance(h_target),
                        std::numeric_limits<double>::infinity(), {{b, a}})) {
        return -1.0;
    }
    if (prove_changes_ &&
        !proven_fan(old_tris, old_surface, new_tris, new_nodes, new_surface, replaced)) {
        staged_.clear();
        return -1.0;
    }
    return worst;
}

bool Remesher::try_collapse(int s, EdgeHandle e) {
    TriMesh& mesh = S(s).mesh;
    const HalfedgeHandle h0 = mesh.halfedge_handle(e, 0), h1 = mesh.halfedge_handle(e, 1);
    const VertexHandle va = mesh.from_vertex_handle(h0), vb = mesh.to_vertex_handle(h0);
    const bool ca = is_corner(s, va), cb = is_corner(s, vb);
    const bool fa = ca || is_feature_vertex(s, va), fb = cb || is_feature_vertex(s, vb);
    const bool on_curve = is_feature_edge(s, e);
    std::vector<Candidate> cand;
    const Vec3 pa = mesh.point(va), pb = mesh.point(vb);
    if (!fa && !fb) {
        cand.push_back({h0, pb});
        cand.push_back({h1, pa});
        const Vec3 mid = ref_->onto_surface(s, 0.5 * (pa + pb));
        cand.push_back({h0, mid});
        // In a fold the surface between the ends may hold only toward one of them.
        cand.push_back({h0, ref_->onto_surface(s, 0.75 * pa + 0.25 * pb)});
        cand.push_back({h0, ref_->onto_surface(s, 0.25 * pa + 0.75 * pb)});
    } else if (!fa) {
        cand.push_back({h0, pb});  // toward the feature node
    } else if (!fb) {
        cand.push_back({h1, pa});
    } else {
        // Both on features: only along a curve, between consecutive nodes of it.
        if (!on_curve || curve(s, e) == 0 || (ca && cb)) return false;
        if (ca) {
            cand.push_back({h1, pa});
        } else if (cb) {
            cand.push_back({h0, pb});
        } else {
            cand.push_back({h0, pb});
            cand.push_back({h1, pa});
            cand.push_back({h0, ref_->onto_curve(curve(s, e), 0.5 * (pa + pb), (pa - pb).norm())});
        }
    }
    const double h_target = 0.5 * (spacing(s, va) + spacing(s, vb));
    double best = -1.0;
    std::size_t best_i = 0;
    std::vector<std::pair<double, std::size_t>> ranked;
    for (std::size_t i = 0; i < cand.size(); ++i) {
        if (!can_collapse(m_, s, cand[i].h)) continue;
        // Bound the valence of the merged node: huge fans make bad triangles and make every
        // later check on them slow.
        const VertexHandle vf = mesh.from_vertex_handle(cand[i].h),
                           vt = mesh.to_vertex_handle(cand[i].h);
        if (mesh.valence(vf) + mesh.valence(vt) > kMaxValence + 3 &&
            mesh.valence(vf) + mesh.valence(vt) - 3 > mesh.valence(vt)) {
            continue;
        }
        const int from = node(s, mesh.from_vertex_handle(cand[i].h));
        const int to = node(s, mesh.to_vertex_handle(cand[i].h));
        const double q = evaluate_collapse(from, to, cand[i].pos, h_target, false);
        if (q >= 0.0) ranked.emplace_back(q, i);
    }
    // The costly intersection check only for the best candidates, best first.
    std::sort(ranked.begin(), ranked.end(), [](const auto& x, const auto& y) {
        return x.first > y.first || (x.first == y.first && x.second < y.second);
    });
    for (const auto& [q, i] : ranked) {
        const int from = node(s, mesh.from_vertex_handle(cand[i].h));
        const int to = node(s, mesh.to_vertex_handle(cand[i].h));
        if (evaluate_collapse(from, to, cand[i].pos, h_target, true) >= 0.0) {
            best = q;
            best_i = i;
            break;
        }
    }
    if (best < 0.0) {
        ++rep_.refused_collapses;
        staged_.clear();
        return false;
    }
    const Candidate c = cand[best_i];
    const int to = node(s, mesh.to_vertex_handle(c.h));
    // Faces that disappear leave the search tree.
    const int from = node(s, mesh.from_vertex_handle(c.h));
    for (const auto& [fs, f] : faces_around(from, to)) {
        index_->remove(face_key(fs, f));
    }
    collapse_edge(m_, s, c.h, c.pos);
    commit_bounds();
    ++rep_.collapses;
    for (const NodeRef& r : m_.links.occurrences(to)) {
        for (auto f : S(r.surface).mesh.vf_range(r.vertex)) store(r.surface, f);
    }
    audit("collapse", {to});
    return true;
}

void Remesher::collapse_pass() {
    std::vector<std::tuple<double, int, int>> items;
    for_each_edge([&](int s, EdgeHandle e) {
        const double l = nlen(s, e);
        if (l < kLo) items.emplace_back(l, s, e.idx());
    });
    std::sort(items.begin(), items.end());
    for (const auto& [l0, s, ei] : items) {
        const EdgeHandle e(ei);
        if (S(s).mesh.status(e).deleted()) continue;
        if (nlen(s, e) >= kLo) continue;
        try_collapse(s, e);
    }
}

}  // namespace geomesh::remesh_detail

// Edge swaps: toward the target valences and better angles.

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

int Remesher::valence_target(int s, VertexHandle v) {
    return S(s).mesh.is_boundary(v) || is_feature_vertex(s, v) ? 4 : 6;
}

void Remesher::flip_pass(bool valence) {
    for (std::size_t si = 0; si < m_.surfaces.size(); ++si) {
        const int s = static_cast<int>(si);
        TriMesh& mesh = S(s).mesh;
        for (auto e : mesh.edges()) {
            if (!can_flip(m_, s, e)) continue;
            auto h = mesh.halfedge_handle(e, 0);
            const VertexHandle a = mesh.from_vertex_handle(h), b = mesh.to_vertex_handle(h);
            const VertexHandle c = mesh.to_vertex_handle(mesh.next_halfedge_handle(h));
            const VertexHandle d =
                mesh.to_vertex_handle(mesh.next_halfedge_handle(mesh.opposite_halfedge_handle(h)));
            const Vec3 pa = mesh.point(a), pb = mesh.point(b), pc = mesh.point(c),
                       pd = mesh.point(d);
            // Before: (a, b, c) and (b, a, d); after: (c, d, b)... oriented as (a, d, c), (b,
            // c, d).
            const Vec3 n0 = unit_normal(pa, pb, pc), n1 = unit_normal(pb, pa, pd);
            const Vec3 m0 = unit_normal(pa, pd, pc), m1 = unit_normal(pb, pc, pd);
            if (m0.sqrnorm() == 0.0 || m1.sqrnorm() == 0.0) continue;
            // Geometric approximation first: the new pair must stay as flat as the old one
            // and must not turn away from it.
            const double flat_old = OpenMesh::dot(n0, n1), flat_new = OpenMesh::dot(m0, m1);
            const Vec3 navg = (n0 + n1).normalized();
            if (OpenMesh::dot(m0, navg) < cos_normal_ || OpenMesh::dot(m1, navg) < cos_normal_)
                continue;
            if (flat_new < std::min(flat_old, 0.985)) continue;  // ~10 degrees
            const double q_old = std::min(min_angle_deg(pa, pb, pc), min_angle_deg(pb, pa, pd));
            const double q_new = std::min(min_angle_deg(pa, pd, pc), min_angle_deg(pb, pc, pd));
            bool do_flip = q_new > q_old + 1e-6 && !valence;
            if (valence) {
                // Valence minus target at each corner (each computed once: valence walks
                // the fan).
                const std::array<int, 4> off = {
                    static_cast<int>(mesh.valence(a)) - valence_target(s, a),
                    static_cast<int>(mesh.valence(b)) - valence_target(s, b),
                    static_cast<int>(mesh.valence(c)) - valence_target(s, c),
                    static_cast<int>(mesh.valence(d)) - valence_target(s, d)};
                auto sq = [](int x) { return x * x; };
                const int before = sq(off[0]) + sq(off[1]) + sq(off[2]) + sq(off[3]);
                const int after = sq(off[0] - 1) + sq(off[1] - 1) + sq(off[2] + 1) + sq(off[3] + 1);
                do_flip = (after < before && q_new >= 0.9 * q_old) ||
                          (after <= before && q_new > q_old + 1e-6);
            }
            if (!do_flip) continue;
            {
                const FaceHandle f0 = mesh.face_handle(h),
                                 f1 = mesh.face_handle(mesh.opposite_halfedge_handle(h));
                std::vector<std::uint64_t> replaced = {face_key(s, f0), face_key(s, f1)};
                std::sort(replaced.begin(), replaced.end());
                const double hh =
                    0.25 * (spacing(s, a) + spacing(s, b) + spacing(s, c) + spacing(s, d));
                // A flip changes the surface's shape where the pair is not flat: the new
                // pair may leave the input, or cross a surface running close by.
                if (!change_allowed("flip", {{pa, pb, pc}, {pb, pa, pd}},
                                    {{{node(s, a), node(s, b), node(s, c)}},
                                     {{node(s, b), node(s, a), node(s, d)}}},
                                    {s, s}, {{pa, pd, pc}, {pb, pc, pd}},
                                    {{{node(s, a), node(s, d), node(s, c)}},
                                     {{node(s, b), node(s, c), node(s, d)}}},
                                    {s, s}, replaced, deviation_tolerance(hh))) {
                    continue;
                }
            }
            flip_edge(m_, s, e);
            commit_bounds();
            ++rep_.flips;
            for (int k = 0; k < 2; ++k) {
                store(s, mesh.face_handle(mesh.halfedge_handle(e, static_cast<unsigned>(k))));
            }
            audit("flip", {node(s, c)});
        }
    }
}

}  // namespace geomesh::remesh_detail

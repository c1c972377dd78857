// Trimming of overshoots after the intersection (paper sec. 3.4): "the portion of the mesh that
// lies between the computed intersection curve and the extended open edges is removed". A
// patch of a horizon (a piece between curves) that has open edges of its own and lies wholly
// within the trim distance of the curves bounding it is such a portion: an extension beyond the
// curve, or a raw overshoot past a fault. Faults are not trimmed (their free tips stay), nor
// the domain's faces.

#include <algorithm>
#include <cmath>
#include <map>

#include "geomesh/core/geometry.h"
#include "geomesh/intersect.h"

namespace geomesh {

namespace {

double point_segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double len2 = ab.sqrnorm();
    const double t = len2 > 0.0 ? std::clamp(OpenMesh::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    return (p - (a + t * ab)).norm();
}

}  // namespace

TrimReport trim_overshoots(Model& model, double distance) {
    TrimReport rep;
    if (!(distance > 0.0)) return rep;
    for (Surface& surf : model.surfaces) {
        if (surf.kind == SurfaceKind::fault || surf.kind == SurfaceKind::boundary) continue;
        TriMesh& m = surf.mesh;
        std::map<int, std::vector<FaceHandle>> by_patch;
        for (auto f : m.faces()) by_patch[m.property(surf.prop.patch, f)].push_back(f);
        if (by_patch.size() < 2) continue;  // a surface no curve splits has nothing beyond one
        for (const auto& [patch, faces] : by_patch) {
            std::vector<std::pair<Vec3, Vec3>> curve;
            std::size_t open = 0;
            for (FaceHandle f : faces) {
                for (auto h : m.fh_range(f)) {
                    const auto opp = m.opposite_halfedge_handle(h);
                    const Vec3 a = m.point(m.from_vertex_handle(h)),
                               b = m.point(m.to_vertex_handle(h));
                    if (m.is_boundary(opp)) {
                        const int na = m.property(surf.prop.node, m.from_vertex_handle(h));
                        const int nb = m.property(surf.prop.node, m.to_vertex_handle(h));
                        if (model.links.fan_size(model, NodePair::make(na, nb)) == 1) {
                            ++open;
                        } else {
                            curve.emplace_back(a, b);
                        }
                    } else if (m.property(surf.prop.patch, m.face_handle(opp)) != patch) {
                        curve.emplace_back(a, b);
                    }
                }
            }
            if (open == 0 || curve.empty()) continue;
            bool within = true;
            double farthest = 0.0;
            for (FaceHandle f : faces) {
                for (auto v : m.fv_range(f)) {
                    double d = std::numeric_limits<double>::infinity();
                    for (const auto& [a, b] : curve)
                        d = std::min(d, point_segment_distance(m.point(v), a, b));
                    farthest = std::max(farthest, d);
                    if (d > distance) {
                        within = false;
                        break;
                    }
                }
                if (!within) break;
            }
            if (!within) continue;
            ++rep.patches;
            rep.triangles += faces.size();
            if (rep.examples.size() < 10) {
                rep.examples.push_back(surf.name + ": " + std::to_string(faces.size()) +
                                       " triangles within " + std::to_string(farthest) +
                                       " of the curve, at " +
                                       format_point(m.calc_face_centroid(faces.front())));
            }
            for (FaceHandle f : faces) m.delete_face(f, true);
        }
    }
    if (rep.patches > 0) model.garbage_collection();
    return rep;
}

}  // namespace geomesh

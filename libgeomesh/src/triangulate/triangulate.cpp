// Horizons from picks (see triangulate.h): a Delaunay triangulation of the picks projected on
// their best-fit plane, then the triangles that do not belong to the horizon taken away:
// - those that cross a fault (exact triangle-triangle test against every fault face near);
// - the long ones (an edge longer than the maximum edge length), face-connected into groups:
//   a group that reaches the outside (the convex hull, or a triangle cut by a fault) is peeled
//   off, so the border follows the data instead of the hull's slivers; a group inside is a hole
//   in the data, bridged unless its area is larger than keep_holes.

#include "geomesh/triangulate.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "geomesh/core/error.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/spatial_index.h"

namespace geomesh {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Fb = CGAL::Triangulation_face_base_with_info_2<int, K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Delaunay = CGAL::Delaunay_triangulation_2<K, Tds>;

}  // namespace

TriangulateReport triangulate_picks(const PickSet& picks,
                                    const Model& faults,
                                    const TriangulateParams& params,
                                    Model& model) {
    TriangulateReport rep;
    rep.name = picks.name;
    rep.picks = picks.points.size();
    if (picks.points.size() < 3) {
        throw InvalidInput(picks.source + ": '" + picks.name +
                           "': " + std::to_string(picks.points.size()) +
                           " picks: a surface needs 3 at least");
    }
    for (const Vec3& p : picks.points) {
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
            throw InvalidInput(picks.source + ": '" + picks.name + "': a pick is not finite");
        }
    }
    // Best-fit plane: the centroid and the covariance's least direction.
    Vec3 c(0.0, 0.0, 0.0);
    for (const Vec3& p : picks.points) c += p;
    c /= static_cast<double>(picks.points.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const Vec3& p : picks.points) {
        const Eigen::Vector3d d(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d ne = eig.eigenvectors().col(0), ue = eig.eigenvectors().col(2);
    if (ne.z() < 0.0) ne = -ne;  // horizons face up (+z)
    Vec3 n(ne.x(), ne.y(), ne.z()), e1(ue.x(), ue.y(), ue.z());
    e1 = (e1 - OpenMesh::dot(e1, n) * n).normalized();
    const Vec3 e2 = OpenMesh::cross(n, e1);

    Delaunay dt;
    std::vector<Vec3> sum;
    std::vector<int> count;
    for (const Vec3& p : picks.points) {
        const Vec3 d = p - c;
        const std::size_t before = dt.number_of_vertices();
        const auto vh = dt.insert(K::Point_2(OpenMesh::dot(d, e1), OpenMesh::dot(d, e2)));
        if (dt.number_of_vertices() == before) {
            // The same position in the plane: one pick, averaged.
            sum[static_cast<std::size_t>(vh->info() - 1)] += p;
            ++count[static_cast<std::size_t>(vh->info() - 1)];
            ++rep.duplicates_merged;
            continue;
        }
        sum.push_back(p);
        count.push_back(1);
        vh->info() = static_cast<int>(sum.size());  // 1-based; 0 = unset
    }
    if (dt.dimension() < 2) {
        throw InvalidInput(picks.source + ": '" + picks.name +
                           "': the picks lie on one line: no surface through them");
    }
    std::vector<Vec3> pos(sum.size());
    for (std::size_t i = 0; i < sum.size(); ++i) pos[i] = sum[i] / static_cast<double>(count[i]);

    // Faces, numbered; their corners and neighbours (-1: outside the hull).
    std::vector<std::array<int, 3>> tri;
    std::vector<std::array<int, 3>> nb;
    int id = 0;
    for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) f->info() = id++;
    for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
        std::array<int, 3> t{}, m{};
        for (int k = 0; k < 3; ++k) {
            t[static_cast<std::size_t>(k)] = f->vertex(k)->info() - 1;
            const auto g = f->neighbor(k);
            m[static_cast<std::size_t>(k)] = dt.is_infinite(g) ? -1 : g->info();
        }
        tri.push_back(t);
        nb.push_back(m);
    }
    const std::size_t nf = tri.size();
    auto corner = [&](std::size_t f, int k) {
        return pos[static_cast<std::size_t>(tri[f][static_cast<std::size_t>(k)])];
    };
    // The maximum edge length: given, or 3 x the median edge.
    double L = params.max_edge;
    if (L <= 0.0) {
        std::vector<double> len;
        for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
            const auto f = e->first;
            const int i = e->second;
            len.push_back((pos[static_cast<std::size_t>(f->vertex(f->cw(i))->info() - 1)] -
                           pos[static_cast<std::size_t>(f->vertex(f->ccw(i))->info() - 1)])
                              .norm());
        }
        std::nth_element(len.begin(), len.begin() + static_cast<std::ptrdiff_t>(len.size() / 2),
                         len.end());
        L = 3.0 * len[len.size() / 2];
    }
    rep.max_edge = L;

    // 0 kept, 1 long, 2 cut by a fault, 3 peeled, 4 hole kept.
    std::vector<std::uint8_t> state(nf, 0);
    std::vector<std::array<Vec3, 3>> fault_tris;
    BoxIndex fault_index(std::max(L, 1e-9));
    for (const Surface& s : faults.surfaces) {
        for (auto f : s.mesh.faces()) {
            auto fv = s.mesh.cfv_iter(f);
            const std::array<Vec3, 3> t = {s.mesh.point(*fv), s.mesh.point(*++fv),
                                           s.mesh.point(*++fv)};
            if (collinear(t[0], t[1], t[2])) continue;
            Box3 box;
            for (const Vec3& p : t) box.extend(p);
            fault_index.insert(fault_tris.size(), box);
            fault_tris.push_back(t);
        }
    }
    for (std::size_t f = 0; f < nf; ++f) {
        const Vec3 a = corner(f, 0), b = corner(f, 1), d = corner(f, 2);
        if (std::max({(a - b).norm(), (b - d).norm(), (d - a).norm()}) > L) state[f] = 1;
        if (fault_tris.empty() || collinear(a, b, d)) continue;
        Box3 box;
        box.extend(a);
        box.extend(b);
        box.extend(d);
        for (std::uint64_t t : fault_index.query(box)) {
            const auto& q = fault_tris[static_cast<std::size_t>(t)];
            if (triangles_intersect(a, b, d, q[0], q[1], q[2])) {
                state[f] = 2;
                break;
            }
        }
    }
    rep.removed_fault = static_cast<std::size_t>(std::count(state.begin(), state.end(), 2));
    // Groups of long faces: peeled when they reach the outside, else holes.
    std::vector<int> group(nf, -1);
    std::vector<std::size_t> stack, members;
    for (std::size_t f0 = 0; f0 < nf; ++f0) {
        if (state[f0] != 1 || group[f0] >= 0) continue;
        members.clear();
        stack.assign(1, f0);
        group[f0] = static_cast<int>(f0);
        bool outside = false;
        double area = 0.0;
        while (!stack.empty()) {
            const std::size_t f = stack.back();
            stack.pop_back();
            members.push_back(f);
            area +=
                0.5 *
                OpenMesh::cross(corner(f, 1) - corner(f, 0), corner(f, 2) - corner(f, 0)).norm();
            for (int g : nb[f]) {
                if (g < 0 || state[static_cast<std::size_t>(g)] == 2) {
                    outside = true;
                } else if (state[static_cast<std::size_t>(g)] == 1 &&
                           group[static_cast<std::size_t>(g)] < 0) {
                    group[static_cast<std::size_t>(g)] = static_cast<int>(f0);
                    stack.push_back(static_cast<std::size_t>(g));
                }
            }
        }
        std::uint8_t to = 0;
        if (outside) {
            to = 3;
            rep.removed_border += members.size();
        } else if (params.keep_holes >= 0.0 && area > params.keep_holes) {
            to = 4;
            ++rep.holes_kept;
            rep.hole_triangles += members.size();
        } else {
            ++rep.holes_bridged;
        }
        for (std::size_t f : members) state[f] = to;
    }

    // The surface: the picks that keep a face, and the kept faces (counter-clockwise in the
    // plane, so their normals point along n).
    Surface& surf = model.add_surface(picks.name, SurfaceKind::horizon);
    const int patch = model.add_patch(surf.id);
    int next_node = 0;
    for (const Surface& s : model.surfaces) {
        for (auto v : s.mesh.vertices())
            next_node = std::max(next_node, s.mesh.property(s.prop.node, v) + 1);
    }
    std::vector<VertexHandle> vh(pos.size());
    std::vector<std::size_t> refused;
    std::streambuf* saved = std::cerr.rdbuf(nullptr);
    for (int pass = 0; pass < 2; ++pass) {
        std::vector<std::size_t> again;
        for (std::size_t f = 0; f < nf; ++f) {
            if (state[f] != 0) continue;
            if (pass == 1 && !std::binary_search(refused.begin(), refused.end(), f)) continue;
            if (tri[f][0] == tri[f][1] || tri[f][1] == tri[f][2] || tri[f][0] == tri[f][2]) {
                throw InvariantViolation("triangulate: a face with a repeated pick");
            }
            std::array<VertexHandle, 3> v;
            for (std::size_t k = 0; k < 3; ++k) {
                const auto p = static_cast<std::size_t>(tri[f][k]);
                if (!vh[p].is_valid()) vh[p] = surf.add_vertex(pos[p], next_node++);
                v[k] = vh[p];
            }
            if (!surf.add_face(v[0], v[1], v[2], patch).is_valid()) again.push_back(f);
        }
        if (pass == 0)
            refused = again;
        else
            rep.dropped_bowtie = again.size();
    }
    std::cerr.rdbuf(saved);
    for (auto f : surf.mesh.faces()) {
        auto fv = surf.mesh.cfv_iter(f);
        const Vec3 a = surf.mesh.point(*fv), b = surf.mesh.point(*++fv), d = surf.mesh.point(*++fv);
        rep.area += 0.5 * OpenMesh::cross(b - a, d - a).norm();
    }
    rep.triangles = surf.mesh.n_faces();
    if (rep.triangles == 0) {
        throw InvalidInput(picks.source + ": '" + picks.name +
                           "': no triangle is left (every one longer than " + std::to_string(L) +
                           " or crossing a fault)");
    }
    return rep;
}

nlohmann::json to_json(const TriangulateReport& r) {
    return {
        {"name", r.name},
        {"picks", r.picks},
        {"duplicates_merged", r.duplicates_merged},
        {"triangles", r.triangles},
        {"max_edge", r.max_edge},
        {"area", r.area},
        {"removed",
         {{"border", r.removed_border}, {"fault", r.removed_fault}, {"holes", r.hole_triangles}}},
        {"holes", {{"kept", r.holes_kept}, {"bridged", r.holes_bridged}}},
        {"dropped_bowtie", r.dropped_bowtie}};
}

}  // namespace geomesh

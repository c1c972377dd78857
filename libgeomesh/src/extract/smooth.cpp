// Dip/azimuth smoothing of the stair case (paper sec. 2): nodes move along the layer normal so
// that the surface lines up with the layers, which takes the steps out of a stair case that
// follows dipping layers.
//
// The layer normal at a node comes from the dip and azimuth properties (the nearest cell), or,
// without them, from the stair case itself: the area-weighted sum of the face normals of the
// node's surface within a radius of three cells. Over a stair case that follows a plane, the
// treads and risers add up to the plane's area vector, so the sum points along the layer
// normal (it is the gradient of the class indicator, smoothed over the radius).
//
// Each iteration moves every free node (a node of one surface only, not on the cube's outer
// faces, not on a curve) half way to the plane through the centroid of its neighbours, along
// the layer normal. A move that would flip or collapse one of its faces is not made. After each
// iteration the model is checked exactly for crossing faces; the nodes of any crossing face go
// back to where they were, until no face crosses.

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>
#include <unordered_map>

#include "classes.h"
#include "geomesh/core/error.h"
#include "geomesh/quality.h"

namespace geomesh::extract_detail {

namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 face_area_vector(const TriMesh& m, FaceHandle f) {
    auto fv = m.cfv_iter(f);
    const Vec3 a = m.point(*fv), b = m.point(*++fv), c = m.point(*++fv);
    return 0.5 * OpenMesh::cross(b - a, c - a);
}

}  // namespace

template <class C>
void smooth_staircase(const Classes<C>& g,
                      const Frame& fr,
                      const CubeHeader& cube,
                      const ExtractParams& params,
                      Model& model,
                      ExtractReport& rep) {
    // Index space of the (merged) cells: u = M^-1 (x - corner 0), corners at integers.
    const Vec3 corner0 = fr.origin - 0.5 * (fr.step[0] + fr.step[1] + fr.step[2]);
    const std::array<Vec3, 3> inv = {OpenMesh::cross(fr.step[1], fr.step[2]) / fr.det,
                                     OpenMesh::cross(fr.step[2], fr.step[0]) / fr.det,
                                     OpenMesh::cross(fr.step[0], fr.step[1]) / fr.det};
    const double cell = std::max({fr.step[0].norm(), fr.step[1].norm(), fr.step[2].norm()});
    const double radius = 3.0 * cell;

    // Dip and azimuth, when given: the nearest input cell's values.
    std::vector<double> dip, azimuth;
    if (!params.dip_property.empty()) {
        dip = read_cube_values(cube, params.dip_property);
        azimuth = read_cube_values(cube, params.azimuth_property);
    }
    const std::array<Vec3, 3> cinv = {
        OpenMesh::cross(cube.step[1], cube.step[2]) /
            OpenMesh::dot(cube.step[0], OpenMesh::cross(cube.step[1], cube.step[2])),
        OpenMesh::cross(cube.step[2], cube.step[0]) /
            OpenMesh::dot(cube.step[0], OpenMesh::cross(cube.step[1], cube.step[2])),
        OpenMesh::cross(cube.step[0], cube.step[1]) /
            OpenMesh::dot(cube.step[0], OpenMesh::cross(cube.step[1], cube.step[2]))};
    const Vec3 up = cube.z_positive_down ? Vec3(0.0, 0.0, -1.0) : Vec3(0.0, 0.0, 1.0);
    auto property_normal = [&](const Vec3& x, Vec3& out) {
        std::array<std::int64_t, 3> q{};
        for (std::size_t d = 0; d < 3; ++d) {
            q[d] = std::clamp<std::int64_t>(std::llround(OpenMesh::dot(cinv[d], x - cube.origin)),
                                            0, cube.dims[d] - 1);
        }
        const std::size_t idx =
            static_cast<std::size_t>(q[0] + cube.dims[0] * (q[1] + cube.dims[1] * q[2]));
        const double d = dip[idx] * kPi / 180.0, a = azimuth[idx] * kPi / 180.0;
        if (!std::isfinite(d) || !std::isfinite(a)) return false;
        out = std::sin(d) * Vec3(std::sin(a), std::cos(a), 0.0) + std::cos(d) * up;
        return true;
    };

    // Layer normal per vertex of each surface, from the area vectors within the radius (a
    // bucket grid of face centroids), oriented like the surface.
    std::vector<std::vector<Vec3>> target(model.surfaces.size());
    for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
        const TriMesh& m = model.surfaces[s].mesh;
        std::unordered_map<std::uint64_t, std::vector<FaceHandle>> bucket;
        auto key = [&](const Vec3& x) {
            auto b = [&](double v) {
                return static_cast<std::uint64_t>(std::floor(v / radius) + (1 << 20)) & 0x1fffff;
            };
            return b(x[0]) << 42 | b(x[1]) << 21 | b(x[2]);
        };
        std::vector<Vec3> centroid(m.n_faces()), area(m.n_faces());
        for (auto f : m.faces()) {
            Vec3 c(0.0, 0.0, 0.0);
            for (auto v : m.fv_range(f)) c += m.point(v);
            centroid[static_cast<std::size_t>(f.idx())] = c / 3.0;
            area[static_cast<std::size_t>(f.idx())] = face_area_vector(m, f);
            bucket[key(c / 3.0)].push_back(f);
        }
        target[s].assign(m.n_vertices(), Vec3(0.0, 0.0, 0.0));
        for (auto v : m.vertices()) {
            const Vec3 x = m.point(v);
            Vec3 sum(0.0, 0.0, 0.0);
            const auto bx = static_cast<std::int64_t>(std::floor(x[0] / radius)),
                       by = static_cast<std::int64_t>(std::floor(x[1] / radius)),
                       bz = static_cast<std::int64_t>(std::floor(x[2] / radius));
            for (std::int64_t dx = -1; dx <= 1; ++dx) {
                for (std::int64_t dy = -1; dy <= 1; ++dy) {
                    for (std::int64_t dz = -1; dz <= 1; ++dz) {
                        const Vec3 probe((static_cast<double>(bx + dx) + 0.5) * radius,
                                         (static_cast<double>(by + dy) + 0.5) * radius,
                                         (static_cast<double>(bz + dz) + 0.5) * radius);
                        auto it = bucket.find(key(probe));
                        if (it == bucket.end()) continue;
                        for (FaceHandle f : it->second) {
                            if ((centroid[static_cast<std::size_t>(f.idx())] - x).sqrnorm() <=
                                radius * radius) {
                                sum += area[static_cast<std::size_t>(f.idx())];
                            }
                        }
                    }
                }
            }
            Vec3 n = sum;
            Vec3 given;
            if (!dip.empty() && property_normal(x, given)) {
                n = OpenMesh::dot(given, sum) < 0.0 ? -given : given;
            }
            const double len = n.norm();
            target[s][static_cast<std::size_t>(v.idx())] =
                len > 0.0 ? n / len : Vec3(0.0, 0.0, 0.0);
        }
    }

    auto misfit = [&]() {
        double sum = 0.0, total = 0.0;
        for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
            const Surface& surf = model.surfaces[s];
            if (surf.kind != SurfaceKind::extracted) continue;
            const TriMesh& m = surf.mesh;
            for (auto f : m.faces()) {
                const Vec3 a = face_area_vector(m, f);
                const double area = a.norm();
                if (area == 0.0) continue;
                Vec3 n(0.0, 0.0, 0.0);
                for (auto v : m.fv_range(f)) n += target[s][static_cast<std::size_t>(v.idx())];
                if (n.norm() == 0.0) continue;
                const double c = std::min(1.0, std::abs(OpenMesh::dot(a, n)) / (area * n.norm()));
                sum += area * std::acos(c) * 180.0 / kPi;
                total += area;
            }
        }
        return total > 0.0 ? sum / total : 0.0;
    };
    rep.misfit_before = misfit();

    // Movers: a node of one surface inside the cube, or a node of an interface on one face of
    // the cube (its curve with the cube's boundary surfaces), which moves in that face with
    // all its occurrences. Nodes on the cube's edges and corners, and curves inside, stay.
    struct Occ {
        std::size_t s;
        VertexHandle v;
    };
    struct Mover {
        std::vector<Occ> occ;
        std::size_t s;  // the surface whose neighbours and layer normal lead the move
        VertexHandle v;
        Vec3 plane_normal;  // zero inside; the cube face's normal on a face
    };
    std::map<int, std::vector<Occ>> by_node;
    for (std::size_t s = 0; s < model.surfaces.size(); ++s) {
        const TriMesh& m = model.surfaces[s].mesh;
        for (auto v : m.vertices())
            by_node[m.property(model.surfaces[s].prop.node, v)].push_back({s, v});
    }
    // Corners are at integer lattice positions u: rounded, not a geometric test.
    auto cube_faces = [&](const Vec3& x, Vec3& normal) {
        int count = 0;
        for (std::size_t d = 0; d < 3; ++d) {
            const auto r = std::llround(OpenMesh::dot(inv[d], x - corner0));
            if (r <= 0 || r >= g.n[d]) {
                ++count;
                normal = inv[d] / inv[d].norm();
            }
        }
        return count;
    };
    std::vector<Mover> movers;
    for (const auto& [node, occ] : by_node) {
        const Surface& s0 = model.surfaces[occ[0].s];
        Vec3 fn(0.0, 0.0, 0.0);
        const int faces = cube_faces(s0.mesh.point(occ[0].v), fn);
        if (faces == 0) {
            if (occ.size() == 1 && !s0.mesh.is_boundary(occ[0].v) &&
                target[occ[0].s][static_cast<std::size_t>(occ[0].v.idx())].sqrnorm() > 0.0) {
                movers.push_back({occ, occ[0].s, occ[0].v, Vec3(0.0, 0.0, 0.0)});
            }
            continue;
        }
        if (faces != 1) continue;
        int lead = -1, interfaces = 0;
        for (std::size_t q = 0; q < occ.size(); ++q) {
            if (model.surfaces[occ[q].s].kind == SurfaceKind::extracted) {
                lead = static_cast<int>(q);
                ++interfaces;
            }
        }
        if (interfaces != 1) continue;  // a curve of interfaces, or the cube face alone
        const Occ& l = occ[static_cast<std::size_t>(lead)];
        if (target[l.s][static_cast<std::size_t>(l.v.idx())].sqrnorm() > 0.0) {
            movers.push_back({occ, l.s, l.v, fn});
        }
    }
    auto flips = [&](const Mover& mv, const Vec3& y) {
        for (const Occ& o : mv.occ) {
            const TriMesh& m = model.surfaces[o.s].mesh;
            for (auto f : m.vf_range(o.v)) {
                const Vec3 before = face_area_vector(m, f);
                std::array<Vec3, 3> p;
                int q = 0;
                for (auto w : m.fv_range(f))
                    p[static_cast<std::size_t>(q++)] = w == o.v ? y : m.point(w);
                const Vec3 after = 0.5 * OpenMesh::cross(p[1] - p[0], p[2] - p[0]);
                if (OpenMesh::dot(before, after) <= 0.0 ||
                    after.sqrnorm() < 1e-6 * before.sqrnorm()) {
                    return true;
                }
            }
        }
        return false;
    };
    std::set<std::size_t> moved_ever;
    for (int it = 0; it < params.smooth_iterations; ++it) {
        // Jacobi: every move from the positions of the iteration before.
        std::vector<std::pair<std::size_t, Vec3>> moves;  // mover, to
        for (std::size_t q = 0; q < movers.size(); ++q) {
            const Mover& mv = movers[q];
            const TriMesh& m = model.surfaces[mv.s].mesh;
            const Vec3 x = m.point(mv.v);
            const Vec3& n = target[mv.s][static_cast<std::size_t>(mv.v.idx())];
            Vec3 c(0.0, 0.0, 0.0);
            int k = 0;
            for (auto w : m.vv_range(mv.v)) {
                c += m.point(w);
                ++k;
            }
            if (k == 0) continue;
            c /= static_cast<double>(k);
            const double h = OpenMesh::dot(c - x, n);
            if (h == 0.0) continue;
            Vec3 y = x + 0.5 * h * n;
            if (mv.plane_normal.sqrnorm() > 0.0) {
                // In the cube's face: along n's part in it, as far as makes the same height.
                Vec3 d = n - OpenMesh::dot(n, mv.plane_normal) * mv.plane_normal;
                const double along = OpenMesh::dot(d, n);
                if (along < 0.25) continue;  // the layers nearly parallel to the face
                d /= along;
                y = x + 0.5 * h * d;
            }
            if (flips(mv, y)) {
                ++rep.smooth_refused;
                continue;
            }
            moves.emplace_back(q, y);
        }
        if (moves.empty()) break;
        // Moves are checked together: a neighbour may have moved too. Faces that flipped with
        // both moves, or that cross another face, take their nodes back (every occurrence).
        std::map<std::pair<std::size_t, int>, std::size_t> mover_of;  // (s, v) -> mover
        std::map<std::size_t, Vec3> back;                             // mover -> from
        for (const auto& [q, to] : moves) {
            const Mover& mv = movers[q];
            back[q] = model.surfaces[mv.s].mesh.point(mv.v);
            for (const Occ& o : mv.occ) {
                model.surfaces[o.s].mesh.set_point(o.v, to);
                mover_of[{o.s, o.v.idx()}] = q;
            }
        }
        const auto orig = back;
        auto before_iteration = [&](std::size_t s, FaceHandle f) {
            const TriMesh& m = model.surfaces[s].mesh;
            std::array<Vec3, 3> p;
            int q = 0;
            for (auto w : m.fv_range(f)) {
                auto o = mover_of.find({s, w.idx()});
                p[static_cast<std::size_t>(q++)] =
                    o != mover_of.end() ? orig.at(o->second) : m.point(w);
            }
            return 0.5 * OpenMesh::cross(p[1] - p[0], p[2] - p[0]);
        };
        for (int pass = 0; pass < 64; ++pass) {
            std::set<std::size_t> undo;
            auto undo_face = [&](std::size_t s, FaceHandle f) {
                for (auto w : model.surfaces[s].mesh.fv_range(f)) {
                    auto o = mover_of.find({s, w.idx()});
                    if (o != mover_of.end() && back.count(o->second)) undo.insert(o->second);
                }
            };
            for (const auto& [q, from] : back) {
                for (const Occ& o : movers[q].occ) {
                    const TriMesh& m = model.surfaces[o.s].mesh;
                    for (auto f : m.vf_range(o.v)) {
                        const Vec3 now = face_area_vector(m, f), before = before_iteration(o.s, f);
                        if (OpenMesh::dot(now, before) <= 0.0 ||
                            now.sqrnorm() < 1e-6 * before.sqrnorm()) {
                            undo_face(o.s, f);
                        }
                    }
                }
            }
            if (undo.empty()) {
                for (const auto& pr : self_intersecting_face_pairs(model)) {
                    undo_face(pr[0], FaceHandle(static_cast<int>(pr[1])));
                    undo_face(pr[2], FaceHandle(static_cast<int>(pr[3])));
                }
            }
            if (undo.empty()) break;
            for (std::size_t q : undo) {
                for (const Occ& o : movers[q].occ)
                    model.surfaces[o.s].mesh.set_point(o.v, back.at(q));
                back.erase(q);
                ++rep.smooth_refused;
            }
        }
        for (const auto& [q, from] : back) moved_ever.insert(q);
        rep.smooth_iterations = it + 1;
    }
    rep.smooth_moved = moved_ever.size();
    rep.misfit_after = misfit();
}

template void smooth_staircase(const Classes<std::uint8_t>&,
                               const Frame&,
                               const CubeHeader&,
                               const ExtractParams&,
                               Model&,
                               ExtractReport&);
template void smooth_staircase(const Classes<std::uint16_t>&,
                               const Frame&,
                               const CubeHeader&,
                               const ExtractParams&,
                               Model&,
                               ExtractReport&);

}  // namespace geomesh::extract_detail

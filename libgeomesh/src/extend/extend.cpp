// Gap closure (paper sec. 3.4, Algorithm 2). See extend.h.

#include "geomesh/extend.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <tuple>

#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/quality.h"

namespace geomesh {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Tri {
    std::array<Vec3, 3> p;
    int surface;  // index in the model; -1 - i for the i-th bounding surface
    int face;     // face index, or -1 for a new strip triangle
};

// Triangles by their bounding boxes (the project's box index; queries come back sorted).
struct Grid {
    std::vector<Tri> tris;
    BoxIndex index;
    explicit Grid(double cell) : index(cell) {}
    void add(const Tri& t) {
        Box3 box;
        for (const Vec3& q : t.p) box.extend(q);
        index.insert(tris.size(), box);
        tris.push_back(t);
    }
    template <class F>
    void near(const Vec3& lo, const Vec3& hi, F&& f) const {
        Box3 box;
        box.extend(lo);
        box.extend(hi);
        for (std::uint64_t id : index.query(box)) f(tris[static_cast<std::size_t>(id)]);
    }
};

bool degenerate(const std::array<Vec3, 3>& t) { return collinear(t[0], t[1], t[2]); }

}  // namespace

void validate(const ExtendParams& p) {
    if (!(p.tolerance >= 0.0) || !std::isfinite(p.tolerance)) {
        throw InvalidInput("tolerance must be > 0 (the close proximity, in model units)");
    }
    for (const auto& [name, t] : p.tolerances) {
        if (!(t > 0.0) || !std::isfinite(t)) {
            throw InvalidInput("tolerance of '" + name + "' must be > 0");
        }
    }
    if (p.tolerance == 0.0 && p.tolerances.empty()) {
        throw InvalidInput("tolerance must be > 0 (the close proximity, in model units)");
    }
    if (!(p.corner_angle_deg > 0.0 && p.corner_angle_deg < 180.0)) {
        throw InvalidInput("corner_angle_deg must be in (0, 180)");
    }
    if (!(p.overshoot >= 0.0) || !std::isfinite(p.overshoot)) {
        throw InvalidInput("overshoot must be >= 0");
    }
}

ExtendReport extend_surfaces(Model& model, const Model& bounds, const ExtendParams& p) {
    validate(p);
    ExtendReport rep;
    const std::size_t ns = model.surfaces.size();
    for (const std::string& name : p.fixed) {
        if (model.find_surface(name) < 0) {
            std::string names;
            for (const Surface& s : model.surfaces) names += (names.empty() ? "" : ", ") + s.name;
            throw InvalidInput("fixed: no surface called '" + name + "' (there are: " + names +
                               ")");
        }
    }
    std::vector<bool> fixed(ns, false), target(ns, false);
    for (std::size_t s = 0; s < ns; ++s) {
        const Surface& surf = model.surfaces[s];
        const bool named = std::find(p.fixed.begin(), p.fixed.end(), surf.name) != p.fixed.end();
        const bool fault = surf.kind == SurfaceKind::fault;
        fixed[s] = named || (fault && !p.extend_faults) || surf.kind == SurfaceKind::boundary;
        target[s] = named || fault || surf.kind == SurfaceKind::boundary;
    }
    rep.fixed_surfaces = static_cast<std::size_t>(std::count(target.begin(), target.end(), true)) +
                         bounds.surfaces.size();
    if (rep.fixed_surfaces == 0) {
        throw InvalidInput(
            "no fixed surface: no fault, no --fixed surface and no domain (--box or --polygon)");
    }
    if (std::count(fixed.begin(), fixed.end(), false) == 0) {
        throw InvalidInput("every surface is fixed: nothing to extend");
    }
    auto tolerance_of = [&](const Surface& s) {
        auto it = p.tolerances.find(s.name);
        if (it == p.tolerances.end()) it = p.tolerances.find(std::string(to_string(s.kind)));
        return it != p.tolerances.end() ? it->second : p.tolerance;
    };
    // Spikes first: a border face with two open edges meeting at a sharp tip (a grid cut along a
    // line, a lone pick on the hull) sticks out of the border, and the strips of its two edges
    // would fold onto each other. It goes (the strips then cover where it was).
    std::vector<std::size_t> spikes(ns, 0);
    const double spike_cos = std::cos(60.0 * kPi / 180.0);
    for (std::size_t s = 0; s < ns; ++s) {
        if (fixed[s]) continue;
        TriMesh& m = model.surfaces[s].mesh;
        for (int pass = 0; pass < 3; ++pass) {
            std::size_t removed = 0;
            for (auto f : m.faces()) {
                if (m.status(f).deleted()) continue;
                for (auto hh : m.fh_range(f)) {
                    const HalfedgeHandle next = m.next_halfedge_handle(hh);
                    if (!m.is_boundary(m.opposite_halfedge_handle(hh)) ||
                        !m.is_boundary(m.opposite_halfedge_handle(next))) {
                        continue;
                    }
                    // Tip: the node between the two open edges.
                    const Vec3 tip = m.point(m.to_vertex_handle(hh));
                    const Vec3 u = m.point(m.from_vertex_handle(hh)) - tip,
                               w = m.point(m.to_vertex_handle(next)) - tip;
                    if (u.norm() > 0.0 && w.norm() > 0.0 &&
                        OpenMesh::dot(u, w) / (u.norm() * w.norm()) > spike_cos &&
                        m.n_faces() - removed > 1) {
                        m.delete_face(f, true);
                        ++removed;
                        break;
                    }
                }
            }
            spikes[s] += removed;
            if (removed == 0) break;
            m.garbage_collection();
        }
    }
    double h = 0.0;
    for (const Surface& s : model.surfaces) h = std::max(h, tolerance_of(s));
    // Targets, and every face (for the crossing checks), in grids.
    Grid targets(std::max(h, 1e-9)), all(std::max(h, 1e-9));
    for (std::size_t s = 0; s < ns; ++s) {
        const TriMesh& m = model.surfaces[s].mesh;
        for (auto f : m.faces()) {
            const Tri t{face_corners(m, f), static_cast<int>(s), f.idx()};
            if (degenerate(t.p)) continue;
            all.add(t);
            if (target[s]) targets.add(t);
        }
    }
    for (std::size_t b = 0; b < bounds.surfaces.size(); ++b) {
        const TriMesh& m = bounds.surfaces[b].mesh;
        for (auto f : m.faces()) {
            const Tri t{face_corners(m, f), -1 - static_cast<int>(b), f.idx()};
            if (!degenerate(t.p)) targets.add(t);
        }
    }
    int next_node = 0;
    for (const Surface& s : model.surfaces)
        for (auto v : s.mesh.vertices())
            next_node = std::max(next_node, s.mesh.property(s.prop.node, v) + 1);
    const double corner_cos = std::cos(p.corner_angle_deg * kPi / 180.0);
    // The closest point of fixed surface `surface` to x, within r of it.
    auto project = [&](int surface, const Vec3& x, double r) -> std::optional<Vec3> {
        std::optional<Vec3> best;
        double best_d2 = r * r;
        targets.near(x - Vec3(r), x + Vec3(r), [&](const Tri& t) {
            if (t.surface != surface) return;
            const Vec3 c = closest_on_triangle(x, t.p[0], t.p[1], t.p[2]).point;
            const double d2 = (c - x).sqrnorm();
            if (d2 < best_d2) best = c, best_d2 = d2;
        });
        return best;
    };
    // A point on both fixed surfaces a and b near x (within r): alternating projections, which
    // converge where the two cross (one step for two perpendicular planes).
    auto meeting_point = [&](int a, int b, const Vec3& x, double r) -> std::optional<Vec3> {
        Vec3 y = x;
        for (int step = 0; step < 200; ++step) {
            const auto ya = project(a, y, r);
            if (!ya) return std::nullopt;
            const auto yb = project(b, *ya, r);
            if (!yb) return std::nullopt;
            if ((*ya - *yb).norm() <= 1e-9 * r) {
                const Vec3 m = 0.5 * (*ya + *yb);
                if ((m - x).norm() > r) return std::nullopt;
                return m;
            }
            y = *yb;
        }
        return std::nullopt;
    };

    for (std::size_t s = 0; s < ns; ++s) {
        if (fixed[s]) continue;
        Surface& surf = model.surfaces[s];
        TriMesh& m = surf.mesh;
        ExtendSurfaceReport sr;
        sr.name = surf.name;
        sr.spikes_removed = spikes[s];
        sr.tolerance = tolerance_of(surf);
        const double T = sr.tolerance;
        // Area-weighted normals of the nodes: a thin triangle at the border (a hull sliver)
        // does not turn them.
        // Area-weighted over the faces of the node that are not slivers (smallest angle under
        // 10 deg: the thin triangles along a border of picks do not say which way the surface
        // goes), then, at the border, over the nodes within two rings, and farther out (up to
        // six rings) where that still finds none.
        std::vector<Vec3> vnormal(m.n_vertices(), Vec3(0.0, 0.0, 0.0));
        const double sliver = std::sin(10.0 * kPi / 180.0);
        for (auto f : m.faces()) {
            const auto t = face_corners(m, f);
            const Vec3 nf = OpenMesh::cross(t[1] - t[0], t[2] - t[0]);
            // sin(angle at each corner) = |n| / (|e1| |e2|)
            const double l0 = (t[1] - t[0]).norm(), l1 = (t[2] - t[1]).norm(),
                         l2 = (t[0] - t[2]).norm();
            const double a2 = nf.norm();
            const double smin =
                std::min({a2 / std::max(l0 * l2, 1e-300), a2 / std::max(l0 * l1, 1e-300),
                          a2 / std::max(l1 * l2, 1e-300)});
            if (smin < sliver) continue;
            for (auto v : m.fv_range(f)) vnormal[static_cast<std::size_t>(v.idx())] += nf;
        }
        for (int round = 0; round < 6; ++round) {
            const std::vector<Vec3> prev = vnormal;
            bool missing = false;
            for (auto v : m.vertices()) {
                if (!m.is_boundary(v)) continue;
                if (round >= 2 && prev[static_cast<std::size_t>(v.idx())].sqrnorm() > 0.0) continue;
                for (auto w : m.vv_range(v)) {
                    vnormal[static_cast<std::size_t>(v.idx())] +=
                        prev[static_cast<std::size_t>(w.idx())];
                }
                missing = missing || vnormal[static_cast<std::size_t>(v.idx())].sqrnorm() == 0.0;
            }
            if (round >= 1 && !missing) break;
        }
        auto outward = [&](HalfedgeHandle hb) {  // hb: a boundary halfedge a -> b
            const VertexHandle va = m.from_vertex_handle(hb), vb = m.to_vertex_handle(hb);
            const Vec3 n = vnormal[static_cast<std::size_t>(va.idx())] +
                           vnormal[static_cast<std::size_t>(vb.idx())];
            const Vec3 o = OpenMesh::cross(n, m.point(vb) - m.point(va));
            return o.norm() > 0.0 ? Vec3(o / o.norm()) : Vec3(0.0, 0.0, 0.0);
        };
        // Loops of open edges, in order.
        std::vector<std::vector<HalfedgeHandle>> loops;
        std::set<int> seen;
        for (auto hh : m.halfedges()) {
            if (!m.is_boundary(hh) || seen.count(hh.idx()) ||
                m.is_boundary(m.opposite_halfedge_handle(hh)))
                continue;
            std::vector<HalfedgeHandle> loop;
            HalfedgeHandle cur = hh;
            do {
                seen.insert(cur.idx());
                loop.push_back(cur);
                cur = m.next_halfedge_handle(cur);
            } while (cur != hh && loop.size() <= m.n_halfedges());
            loops.push_back(loop);
        }
        const int patch = loops.empty() ? -1 : model.add_patch(surf.id, "extension");
        struct Ray {
            bool hit = false;
            double length = 0.0;
            std::vector<int> targets;  // the fixed surfaces the ray meets within the tolerance
            std::vector<int> touched;  // and those it runs along (in their plane)
            bool domain = false;       // the nearest is a face of the domain
            int nearest = 0;           // the nearest fixed surface
            Vec3 dir;
            std::vector<VertexHandle> chain;  // base vertex first
        };
        std::vector<std::tuple<VertexHandle, VertexHandle, VertexHandle>> new_faces;
        for (const auto& loop : loops) {
            sr.open_edges += loop.size();
            const std::size_t n = loop.size();
            // Per node of the loop (the start of loop[i]): its direction, corner, target.
            std::vector<Ray> ray(n);
            std::vector<bool> corner(n, false);
            for (std::size_t i = 0; i < n; ++i) {
                const HalfedgeHandle in = loop[(i + n - 1) % n], out = loop[i];
                const Vec3 x = m.point(m.from_vertex_handle(out));
                const Vec3 e0 = x - m.point(m.from_vertex_handle(in)),
                           e1 = m.point(m.to_vertex_handle(out)) - x;
                if (e0.norm() > 0.0 && e1.norm() > 0.0 &&
                    OpenMesh::dot(e0, e1) / (e0.norm() * e1.norm()) < corner_cos) {
                    corner[i] = true;
                }
            }
            // The ray of node i along d (in the node's tangent plane): the fixed surfaces it
            // meets within the tolerance, the nearest.
            auto cast = [&](std::size_t i, Vec3 d) {
                const VertexHandle v = m.from_vertex_handle(loop[i]);
                const Vec3 x = m.point(v);
                ray[i] = Ray();
                Vec3 vn = vnormal[static_cast<std::size_t>(v.idx())];
                if (vn.norm() > 0.0) {
                    vn /= vn.norm();
                    d -= OpenMesh::dot(d, vn) * vn;
                }
                if (d.norm() == 0.0) return;
                d /= d.norm();
                ray[i].dir = d;
                ray[i].chain.assign(1, v);
                const Vec3 y = x + T * d;
                Vec3 lo = x, hi = x;
                lo.minimize(y), hi.maximize(y);
                // Per fixed surface met, its nearest point along the ray.
                std::map<int, double> met;
                std::set<int> touched;
                targets.near(lo, hi, [&](const Tri& t) {
                    if (t.surface == static_cast<int>(s)) return;
                    if (!segment_intersects_triangle(x, y, t.p[0], t.p[1], t.p[2])) return;
                    const Vec3 nt = OpenMesh::cross(t.p[1] - t.p[0], t.p[2] - t.p[0]);
                    const double den = OpenMesh::dot(nt, d);
                    // Along the surface's plane (the ray in it, as on a face of the box it
                    // runs along, or along a fault that ends on the one it goes to): not
                    // ahead of the node, but touched: the strip may meet it.
                    if (den == 0.0) {
                        touched.insert(t.surface);
                        return;
                    }
                    const double dist = std::max(0.0, OpenMesh::dot(nt, t.p[0] - x) / den);
                    auto [it, fresh] = met.emplace(t.surface, dist);
                    if (!fresh) it->second = std::min(it->second, dist);
                });
                if (met.empty()) return;
                // The nearest. Where it is a face of the domain, the extension goes on to the
                // tolerance: beyond the face is outside, removed by gm-intersect, and near a
                // corner of the box the strips on either side then cover the corner. A fault
                // is never passed (but by the overshoot).
                ray[i].hit = true;
                ray[i].length = std::numeric_limits<double>::infinity();
                int nearest = 0;
                for (const auto& [surface, dist] : met) {
                    if (dist < ray[i].length) {
                        ray[i].length = dist;
                        nearest = surface;
                    }
                    ray[i].targets.push_back(surface);
                }
                ray[i].touched.assign(touched.begin(), touched.end());
                ray[i].domain = nearest < 0;
                ray[i].nearest = nearest;
                if (ray[i].domain) ray[i].length = T;
            };
            // Outward, across the node's two open edges.
            for (std::size_t i = 0; i < n; ++i) {
                cast(i, outward(loop[(i + n - 1) % n]) + outward(loop[i]));
            }
            // A corner whose neighbours do not go to a face of the domain goes instead toward
            // the nearest point of the faults within the tolerance (the paper projects corners
            // onto the fixed surface): where a border zigzags, every step between corners then
            // reaches the fault beside its neighbours instead of along the step, into theirs.
            // (Near the domain's faces, the rays along the border and the corner triangles
            // cover its edges.)
            for (std::size_t i = 0; i < n; ++i) {
                if (!corner[i]) continue;
                const Ray& before = ray[(i + n - 1) % n];
                const Ray& after = ray[(i + 1) % n];
                if ((before.hit && before.domain) || (after.hit && after.domain) ||
                    (ray[i].hit && ray[i].domain)) {
                    continue;
                }
                const Vec3 x = m.point(m.from_vertex_handle(loop[i]));
                std::optional<Vec3> near;
                double best = T * T;
                bool on_border = false;  // the nearest point is on the fault's free edge
                targets.near(x - Vec3(T), x + Vec3(T), [&](const Tri& t) {
                    if (t.surface == static_cast<int>(s) || t.surface < 0) return;
                    const ClosestPoint c = closest_on_triangle(x, t.p[0], t.p[1], t.p[2]);
                    const double d2 = (c.point - x).sqrnorm();
                    if (d2 >= best) return;
                    near = c.point;
                    best = d2;
                    const TriMesh& tm = model.surfaces[static_cast<std::size_t>(t.surface)].mesh;
                    const FaceHandle tf(t.face);
                    on_border = false;
                    if (c.feature < 3) {
                        auto fv = tm.cfv_iter(tf);
                        for (int k = 0; k < c.feature; ++k) ++fv;
                        on_border = tm.is_boundary(*fv);
                    } else if (c.feature < 6) {
                        // Edge ab, bc, ca: the halfedge from corner feature - 3.
                        auto fh = tm.cfh_iter(tf);
                        // cfh starts at the halfedge into the first corner's successor: find
                        // the one leaving corner (feature - 3).
                        auto fv = tm.cfv_iter(tf);
                        for (int k = 0; k < c.feature - 3; ++k) ++fv;
                        const VertexHandle from = *fv;
                        for (int k = 0; k < 3; ++k, ++fh) {
                            if (tm.from_vertex_handle(*fh) == from) {
                                on_border = tm.is_boundary(tm.edge_handle(*fh));
                            }
                        }
                    }
                });
                if (on_border) continue;
                const Vec3 d = outward(loop[(i + n - 1) % n]) + outward(loop[i]);
                // Only ahead of the border (not back across the surface).
                if (near && OpenMesh::dot(*near - x, d) > 0.0) cast(i, *near - x);
            }
            sr.corners += static_cast<std::size_t>(std::count(corner.begin(), corner.end(), true));
            sr.segments += std::max<std::size_t>(
                1, static_cast<std::size_t>(std::count(corner.begin(), corner.end(), true)));
            // Edges to extend: both ends reach a fixed surface, the edge's face does not already
            // cross one. Interior nodes of a run overshoot; corners and run ends stop on it.
            std::vector<bool> edge_on(n, false);
            for (std::size_t i = 0; i < n; ++i) {
                const std::size_t j = (i + 1) % n;
                if (!ray[i].hit || !ray[j].hit) continue;
                const FaceHandle f = m.face_handle(m.opposite_halfedge_handle(loop[i]));
                const auto ft = face_corners(m, f);
                bool crosses = false;
                Vec3 lo = ft[0], hi = ft[0];
                for (const Vec3& q : ft) lo.minimize(q), hi.maximize(q);
                targets.near(lo, hi, [&](const Tri& t) {
                    // Only the surface it would be extended to counts.
                    const bool its =
                        std::count(ray[i].targets.begin(), ray[i].targets.end(), t.surface) > 0 ||
                        std::count(ray[j].targets.begin(), ray[j].targets.end(), t.surface) > 0;
                    if (crosses || !its) return;
                    // Crossing, not touching: corners on both sides of the face's plane (a
                    // node lying on the fault leaves the gap beside it to close).
                    bool above = false, below = false;
                    for (const Vec3& q : ft) {
                        const int o = orientation(t.p[0], t.p[1], t.p[2], q);
                        above = above || o > 0;
                        below = below || o < 0;
                    }
                    if (above && below &&
                        triangles_intersect(ft[0], ft[1], ft[2], t.p[0], t.p[1], t.p[2])) {
                        crosses = true;
                    }
                });
                if (crosses) {
                    ++sr.already_crossing;
                    continue;
                }
                if (ray[i].length == 0.0 && ray[j].length == 0.0) continue;  // on it already
                edge_on[i] = true;
            }
            auto local_edge = [&](std::size_t i) {
                const Vec3 x = m.point(m.from_vertex_handle(loop[i]));
                return 0.5 * ((x - m.point(m.to_vertex_handle(loop[i]))).norm() +
                              (x - m.point(m.from_vertex_handle(loop[(i + n - 1) % n]))).norm());
            };
            for (std::size_t i = 0; i < n; ++i) {
                if (!edge_on[i]) continue;
                const std::size_t j = (i + 1) % n;
                // The two chains of points along the rays of i and j.
                auto points_of = [&](std::size_t q) {
                    const bool end = corner[q] || !edge_on[q] || !edge_on[(q + n - 1) % n];
                    const double len =
                        ray[q].length + (end || ray[q].domain ? 0.0 : p.overshoot * local_edge(q));
                    const double le = std::max(local_edge(q), 1e-12);
                    const int k = std::max(1, static_cast<int>(std::ceil(len / le - 1e-9)));
                    const Vec3 x = m.point(ray[q].chain[0]);
                    std::vector<Vec3> pts{x};
                    if (len == 0.0) return pts;  // on the surface already: the strip fans out
                    for (int r = 1; r <= k; ++r) pts.push_back(x + (len * r / k) * ray[q].dir);
                    return pts;
                };
                const std::vector<Vec3> pa = points_of(i), pb = points_of(j);
                // The ladder between the chains: advance the side whose next point is lower.
                std::vector<std::array<std::pair<int, int>, 3>> tris;  // (side, index)
                std::size_t ia = 0, ib = 0;
                while (ia + 1 < pa.size() || ib + 1 < pb.size()) {
                    const double fa =
                        ia + 1 < pa.size() ? double(ia + 1) / double(pa.size() - 1) : 2.0;
                    const double fb =
                        ib + 1 < pb.size() ? double(ib + 1) / double(pb.size() - 1) : 2.0;
                    if (fb <= fa) {
                        tris.push_back({{{0, static_cast<int>(ia)},
                                         {1, static_cast<int>(ib)},
                                         {1, static_cast<int>(ib + 1)}}});
                        ++ib;
                    } else {
                        tris.push_back({{{0, static_cast<int>(ia)},
                                         {1, static_cast<int>(ib)},
                                         {0, static_cast<int>(ia + 1)}}});
                        ++ia;
                    }
                }
                // Where the rays end on different fixed surfaces (two faces of the domain, a
                // fault and a face, two faults), the strip between them cuts the corner where
                // those meet: one more triangle reaches out to a point on both.
                Vec3 corner_at;
                bool with_corner = false;
                if (ray[i].nearest != ray[j].nearest) {
                    const Vec3 far = 0.5 * (pa.back() + pb.back());
                    Vec3 out = far - 0.5 * (pa.front() + pb.front());
                    const auto c = meeting_point(ray[i].nearest, ray[j].nearest, far, T);
                    if (c && out.norm() > 0.0) {
                        out /= out.norm();
                        // Past two faces of the domain (clipped off by gm-intersect, so
                        // that no vertex lies on the domain's edge); past faults by the
                        // overshoot, as elsewhere.
                        const bool faces = ray[i].nearest < 0 && ray[j].nearest < 0;
                        const double beyond = (faces ? 1.0 : p.overshoot) * local_edge(i);
                        corner_at = *c + beyond * out;
                        if (OpenMesh::dot(corner_at - far, out) > 0.0) {
                            tris.push_back({{{0, static_cast<int>(pa.size() - 1)},
                                             {1, static_cast<int>(pb.size() - 1)},
                                             {2, 0}}});
                            with_corner = true;
                        }
                    }
                }
                auto at = [&](const std::pair<int, int>& c) {
                    return c.first == 0   ? pa[static_cast<std::size_t>(c.second)]
                           : c.first == 1 ? pb[static_cast<std::size_t>(c.second)]
                                          : corner_at;
                };
                // Exact checks: no strip triangle meets another surface (but its targets at
                // the far end) or this surface away from the edge, or an earlier strip.
                auto clear = [&](const std::array<std::pair<int, int>, 3>& t) {
                    const std::array<Vec3, 3> q = {at(t[0]), at(t[1]), at(t[2])};
                    if (degenerate(q)) return false;
                    Vec3 lo = q[0], hi = q[0];
                    for (const Vec3& x : q) lo.minimize(x), hi.maximize(x);
                    bool ok = true;
                    all.near(lo, hi, [&](const Tri& o) {
                        if (!ok) return;
                        auto in = [&](const std::vector<int>& v) {
                            return std::count(v.begin(), v.end(), o.surface) > 0;
                        };
                        if (in(ray[i].targets) || in(ray[j].targets) || in(ray[i].touched) ||
                            in(ray[j].touched)) {
                            return;
                        }
                        // Corners at the same point are one node: triangles may share
                        // them (the edge's nodes, a neighbouring strip's ray), and must meet
                        // nowhere else (exact).
                        std::array<int, 3> qa = {0, 1, 2}, ob = {3, 4, 5};
                        for (std::size_t u = 0; u < 3; ++u) {
                            for (std::size_t w = 0; w < 3; ++w) {
                                if (o.p[w] == q[u]) ob[w] = qa[u];
                            }
                        }
                        if (triangles_meet(q, qa, o.p, ob)) ok = false;
                    });
                    return ok;
                };
                // The corner triangle goes alone when it would cross something; the strip stays.
                if (with_corner && !clear(tris.back())) {
                    tris.pop_back();
                    ++sr.refused_corner_points;
                    with_corner = false;
                }
                if (!std::all_of(tris.begin(), tris.end(), clear)) {
                    ++sr.refused_crossing;
                    edge_on[i] = false;
                    continue;
                }
                if (with_corner) ++sr.corner_points;
                // Make the chains' vertices (shared with the neighbouring edges' strips).
                auto vertex_at = [&](std::size_t q, const std::vector<Vec3>& pts, int r) {
                    Ray& ry = ray[q];
                    if (ry.chain.size() != pts.size()) {
                        ry.chain.resize(1);
                        for (std::size_t c = 1; c < pts.size(); ++c) {
                            ry.chain.push_back(surf.add_vertex(pts[c], next_node++));
                        }
                        ++sr.nodes_extended;
                        sr.longest_extension =
                            std::max(sr.longest_extension, (pts.back() - pts[0]).norm());
                    }
                    return ry.chain[static_cast<std::size_t>(r)];
                };
                for (const auto& t : tris) {
                    std::array<VertexHandle, 3> v;
                    for (std::size_t c = 0; c < 3; ++c) {
                        v[c] = t[c].first == 0   ? vertex_at(i, pa, t[c].second)
                               : t[c].first == 1 ? vertex_at(j, pb, t[c].second)
                                                 : surf.add_vertex(corner_at, next_node++);
                    }
                    new_faces.emplace_back(v[0], v[1], v[2]);
                    all.add(Tri{{at(t[0]), at(t[1]), at(t[2])}, static_cast<int>(s), -1});
                }
            }
            for (std::size_t i = 0; i < n; ++i) {
                if (!edge_on[i] && !(ray[i].hit && ray[(i + 1) % n].hit)) {
                    ++sr.left_open;
                    if (rep.open_examples.size() < 10) {
                        const Vec3 a = m.point(m.from_vertex_handle(loop[i])),
                                   b = m.point(m.to_vertex_handle(loop[i]));
                        rep.open_examples.push_back(
                            {surf.name, 0.5 * (a + b),
                             "no fixed surface within " + std::to_string(T)});
                    }
                }
            }
        }
        std::streambuf* saved = std::cerr.rdbuf(nullptr);
        for (const auto& [a, b, c] : new_faces) {
            if (surf.add_face(a, b, c, patch).is_valid()) {
                ++sr.strip_triangles;
            } else {
                ++sr.refused_crossing;
            }
        }
        std::cerr.rdbuf(saved);
        rep.surfaces.push_back(sr);
    }
    model.rebuild_links();
    return rep;
}

nlohmann::json to_json(const ExtendReport& r) {
    nlohmann::json surfaces = nlohmann::json::array();
    for (const ExtendSurfaceReport& s : r.surfaces) {
        surfaces.push_back({{"name", s.name},
                            {"tolerance", s.tolerance},
                            {"open_edges", s.open_edges},
                            {"segments", s.segments},
                            {"corners", s.corners},
                            {"nodes_extended", s.nodes_extended},
                            {"strip_triangles", s.strip_triangles},
                            {"refused_crossing", s.refused_crossing},
                            {"already_crossing", s.already_crossing},
                            {"spikes_removed", s.spikes_removed},
                            {"corner_points", s.corner_points},
                            {"refused_corner_points", s.refused_corner_points},
                            {"left_open", s.left_open},
                            {"longest_extension", s.longest_extension}});
    }
    nlohmann::json open = nlohmann::json::array();
    for (const ExtendOpen& o : r.open_examples) {
        open.push_back(
            {{"surface", o.surface}, {"at", {o.at[0], o.at[1], o.at[2]}}, {"why", o.why}});
    }
    return {{"fixed_surfaces", r.fixed_surfaces}, {"surfaces", surfaces}, {"left_open", open}};
}

}  // namespace geomesh

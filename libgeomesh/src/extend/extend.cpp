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

/// Whether triangles a and b meet anywhere but in the corners they share (corners at the same
/// point are one node: a strip shares the border's nodes and its neighbours' rays), exactly.
bool meet_apart(const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b) {
    std::array<int, 3> na = {0, 1, 2}, nb = {3, 4, 5};
    for (std::size_t u = 0; u < 3; ++u)
        for (std::size_t w = 0; w < 3; ++w)
            if (b[w] == a[u]) nb[w] = na[u];
    return triangles_meet(a, na, b, nb);
}

/// The axis a surface with normal n is best seen along (its largest component): dropping that
/// coordinate projects exactly.
int view_axis(const Vec3& n) {
    const double ax = std::abs(n[0]), ay = std::abs(n[1]), az = std::abs(n[2]);
    return az >= ax && az >= ay ? 2 : (ax >= ay ? 0 : 1);
}

/// Whether the interiors of triangles a and b overlap seen along `axis` (exact orientations of
/// the projections: two triangles sharing an edge or a node do not). A strip of a surface laid
/// over the surface itself a rounding error above it meets nothing in space, but folds the
/// surface: seen along its normal, it overlaps. Degenerate projections overlap nothing.
bool overlap_seen_along(int axis, const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b) {
    auto flat = [axis](const Vec3& p) {
        return axis == 2 ? p : axis == 0 ? Vec3(p[1], p[2], p[0]) : Vec3(p[2], p[0], p[1]);
    };
    auto orient = [&](const Vec3& p, const Vec3& q, const Vec3& r) {
        return orientation_xy(flat(p), flat(q), flat(r));
    };
    const int sa = orient(a[0], a[1], a[2]), sb = orient(b[0], b[1], b[2]);
    if (sa == 0 || sb == 0) return false;
    // Separated when all of one's corners lie on or outside a side line of the other.
    auto separates = [&](const std::array<Vec3, 3>& t, int st, const std::array<Vec3, 3>& o) {
        for (std::size_t k = 0; k < 3; ++k) {
            bool outside = true;
            for (const Vec3& c : o) outside = outside && st * orient(t[k], t[(k + 1) % 3], c) <= 0;
            if (outside) return true;
        }
        return false;
    };
    return !separates(a, sa, b) && !separates(b, sb, a);
}

/// Whether triangle q, added to a surface, would fold onto face o of the same surface: o lies
/// in q's plane but for rounding errors (1e-9 of q's size; crossing at an angle, they meet in
/// space, which triangles_meet decides), and the two overlap seen along the surface (axis).
bool folds_onto(int axis, const std::array<Vec3, 3>& q, const std::array<Vec3, 3>& o) {
    double size = 0.0;
    for (std::size_t k = 0; k < 3; ++k) size = std::max(size, (q[k] - q[(k + 1) % 3]).norm());
    Vec3 n = OpenMesh::cross(q[1] - q[0], q[2] - q[0]);
    if (n.norm() == 0.0) return false;
    n /= n.norm();
    for (const Vec3& c : o) {
        if (std::abs(OpenMesh::dot(c - q[0], n)) > 1e-9 * size) return false;
    }
    return overlap_seen_along(axis, q, o);
}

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
    // Notches next: where a border cut from a grid steps (a staircase), the node at the inner
    // corner of each step is turned away from the fault, and rays along the border there run
    // along the fault instead of to it. Within the tolerance of a fault, the triangle across
    // each such node (interior angle over 200 deg, the step's two open edges, its third side
    // under twice the tolerance) is added, as long as it meets nothing (exactly) but a fault
    // those edges already cross; the staircase becomes the diagonal it stands for.
    std::vector<std::size_t> notches(ns, 0);
    std::vector<int> patches(ns, -1);  // each surface's "extension" patch, made when first used
    auto extension_patch = [&](std::size_t s) {
        if (patches[s] < 0) patches[s] = model.add_patch(model.surfaces[s].id, "extension");
        return patches[s];
    };
    auto near_target = [&](int s, const Vec3& x, double r) {
        bool found = false;
        targets.near(x - Vec3(r), x + Vec3(r), [&](const Tri& t) {
            if (found || t.surface == s || t.surface < 0) return;
            found = (closest_on_triangle(x, t.p[0], t.p[1], t.p[2]).point - x).sqrnorm() <= r * r;
        });
        return found;
    };
    for (std::size_t s = 0; s < ns; ++s) {
        if (fixed[s]) continue;
        Surface& surf = model.surfaces[s];
        TriMesh& m = surf.mesh;
        const double T = tolerance_of(surf);
        const int si = static_cast<int>(s);
        for (int pass = 0; pass < 8; ++pass) {
            std::vector<HalfedgeHandle> candidates;
            for (auto hh : m.halfedges()) {
                if (!m.is_boundary(hh)) continue;
                const HalfedgeHandle hp = m.prev_halfedge_handle(hh);
                const VertexHandle v = m.from_vertex_handle(hh);
                // The interior angle at v: the angles of its faces there.
                double angle = 0.0;
                for (auto oh : m.voh_range(v)) {
                    if (m.is_boundary(oh)) continue;
                    const Vec3 a = m.point(m.to_vertex_handle(oh)) - m.point(v),
                               b = m.point(m.to_vertex_handle(m.next_halfedge_handle(oh))) -
                                   m.point(v);
                    angle += std::atan2(OpenMesh::cross(a, b).norm(), OpenMesh::dot(a, b));
                }
                if (angle * 180.0 / kPi <= 200.0) continue;
                const Vec3 a = m.point(m.from_vertex_handle(hp)),
                           b = m.point(m.to_vertex_handle(hh));
                const Vec3 x = m.point(v);
                // Not a slit closing up (the step's edges are sides of a real triangle).
                const double lp = (a - x).norm(), ln = (b - x).norm();
                if (lp == 0.0 || ln == 0.0 || (a - b).norm() > 2.0 * T) continue;
                if (OpenMesh::dot(a - x, b - x) / (lp * ln) > std::cos(10.0 * kPi / 180.0))
                    continue;
                if (!near_target(si, x, T) || !near_target(si, a, T) || !near_target(si, b, T))
                    continue;
                candidates.push_back(hh);
            }
            std::size_t added = 0;
            std::set<int> touched;  // nodes of the triangles added in this pass
            for (const HalfedgeHandle hh : candidates) {
                if (!m.is_boundary(hh)) continue;
                const HalfedgeHandle hp = m.prev_halfedge_handle(hh);
                const VertexHandle vp = m.from_vertex_handle(hp), v = m.from_vertex_handle(hh),
                                   vn = m.to_vertex_handle(hh);
                if (touched.count(vp.idx()) || touched.count(v.idx()) || touched.count(vn.idx()))
                    continue;
                if (m.find_halfedge(vn, vp).is_valid() || m.find_halfedge(vp, vn).is_valid())
                    continue;
                const std::array<Vec3, 3> q = {m.point(vp), m.point(v), m.point(vn)};
                if (degenerate(q)) continue;
                Vec3 lo = q[0], hi = q[0];
                for (const Vec3& y : q) lo.minimize(y), hi.maximize(y);
                // A fault the step's edges already cross, the triangle may cross too; any
                // other it may not meet (the two sides of a slit along a fault are two blocks).
                std::set<int> crossed;
                for (std::size_t e = 0; e < 2; ++e) {
                    const Vec3 &ea = q[e], &eb = q[e + 1];
                    Vec3 elo = ea, ehi = ea;
                    elo.minimize(eb), ehi.maximize(eb);
                    targets.near(elo, ehi, [&](const Tri& t) {
                        if (t.surface < 0 || t.surface == si) return;
                        if (orientation(t.p[0], t.p[1], t.p[2], ea) *
                                    orientation(t.p[0], t.p[1], t.p[2], eb) <
                                0 &&
                            segment_intersects_triangle(ea, eb, t.p[0], t.p[1], t.p[2])) {
                            crossed.insert(t.surface);
                        }
                    });
                }
                bool ok = true;
                const int axis = view_axis(OpenMesh::cross(q[1] - q[0], q[2] - q[0]));
                const Vec3 pad(1e-6 * (hi - lo).norm());
                all.near(lo - pad, hi + pad, [&](const Tri& o) {
                    if (!ok || crossed.count(o.surface)) return;
                    if (meet_apart(q, o.p) || (o.surface == si && folds_onto(axis, q, o.p)))
                        ok = false;
                });
                if (!ok) continue;
                const FaceHandle f = surf.add_face(vp, v, vn, extension_patch(s));
                if (!f.is_valid()) continue;
                all.add(Tri{q, si, f.idx()});
                touched.insert({vp.idx(), v.idx(), vn.idx()});
                ++added;
            }
            notches[s] += added;
            if (added == 0) break;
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
        sr.notches_filled = notches[s];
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
        const int patch = loops.empty() ? patches[s] : extension_patch(s);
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
            // Whether direction d leaves node i into the open side of the border, at least
            // 10 deg from both of its open edges (seen along the node's normal, the open side
            // runs counter-clockwise from the next edge to the previous one): a ray along or
            // behind an edge of its own would lay its strip on the surface.
            auto leaves = [&](std::size_t i, const Vec3& d) {
                Vec3 nv = vnormal[static_cast<std::size_t>(m.from_vertex_handle(loop[i]).idx())];
                if (nv.norm() == 0.0) return true;
                nv /= nv.norm();
                const Vec3 x = m.point(m.from_vertex_handle(loop[i]));
                auto flat = [&](Vec3 a) { return Vec3(a - OpenMesh::dot(a, nv) * nv); };
                const Vec3 en = flat(m.point(m.to_vertex_handle(loop[i])) - x),
                           ep = flat(m.point(m.from_vertex_handle(loop[(i + n - 1) % n])) - x),
                           dd = flat(d);
                auto angle = [&](const Vec3& a, const Vec3& b) {
                    const double t =
                        std::atan2(OpenMesh::dot(nv, OpenMesh::cross(a, b)), OpenMesh::dot(a, b));
                    return t < 0.0 ? t + 2.0 * kPi : t;
                };
                const double margin = 10.0 * kPi / 180.0, phi = angle(en, dd);
                return phi > margin && phi < angle(en, ep) - margin;
            };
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
                    // A node on a face of the domain already (a grid's row on the box's side)
                    // has it beside it, not ahead: rays from it go into the box.
                    if (den == 0.0 ||
                        (t.surface < 0 && orientation(t.p[0], t.p[1], t.p[2], x) == 0)) {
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
                // A fault within the tolerance comes before a face of the domain: a node just
                // outside the box beside a fault goes to the fault, across the face.
                int nearest = 0;
                for (const bool faults : {true, false}) {
                    for (const auto& [surface, dist] : met) {
                        if ((surface >= 0) == faults && dist < ray[i].length) {
                            ray[i].length = dist;
                            nearest = surface;
                        }
                    }
                    if (ray[i].length < std::numeric_limits<double>::infinity()) break;
                }
                for (const auto& [surface, dist] : met) ray[i].targets.push_back(surface);
                ray[i].touched.assign(touched.begin(), touched.end());
                ray[i].domain = nearest < 0;
                ray[i].nearest = nearest;
                if (ray[i].domain) ray[i].length = T;
            };
            // Outward, across the node's two open edges.
            for (std::size_t i = 0; i < n; ++i) {
                cast(i, outward(loop[(i + n - 1) % n]) + outward(loop[i]));
            }
            // Node i's ray toward its nearest point of the faults (of fault `only` if >= 0)
            // within the tolerance, where that is ahead of the border and not on the fault's
            // free edge.
            auto toward_nearest = [&](std::size_t i, int only) {
                const Vec3 x = m.point(m.from_vertex_handle(loop[i]));
                std::optional<Vec3> near;
                double best = T * T;
                bool on_border = false;  // the nearest point is on the fault's free edge
                targets.near(x - Vec3(T), x + Vec3(T), [&](const Tri& t) {
                    if (t.surface == static_cast<int>(s) || t.surface < 0 ||
                        (only >= 0 && t.surface != only))
                        return;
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
                if (on_border) return;
                const Vec3 d = outward(loop[(i + n - 1) % n]) + outward(loop[i]);
                // Only ahead of the border (not back across the surface).
                if (near && OpenMesh::dot(*near - x, d) > 0.0 && leaves(i, *near - x))
                    cast(i, *near - x);
            };
            // Rays that reach a fault go to its nearest point instead: square to it, they are
            // parallel where the border is not (a jagged or oblique border's normals cross each
            // other before the fault), and the strips between them do not fold.
            for (std::size_t i = 0; i < n; ++i) {
                if (ray[i].hit && !ray[i].domain) toward_nearest(i, ray[i].nearest);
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
                toward_nearest(i, -1);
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
                    // Only the surface it would be extended to counts (a face of the domain
                    // the border runs across, beside the fault, leaves the gap to the fault).
                    const bool its = t.surface == ray[i].nearest || t.surface == ray[j].nearest;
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
                // Seen along the surface there (for the checks that the strip does not fold).
                const int axis = view_axis(
                    vnormal[static_cast<std::size_t>(m.from_vertex_handle(loop[i]).idx())] +
                    vnormal[static_cast<std::size_t>(m.to_vertex_handle(loop[i]).idx())]);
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
                    // (A flat strip's box is flat: the surface a rounding error off it too.)
                    const Vec3 pad(1e-6 * (hi - lo).norm());
                    lo -= pad, hi += pad;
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
                        if (meet_apart(q, o.p) ||
                            (o.surface == static_cast<int>(s) && folds_onto(axis, q, o.p)))
                            ok = false;
                    });
                    return ok;
                };
                // The corner triangle goes alone when it would cross something; the strip stays.
                if (with_corner && !clear(tris.back())) {
                    tris.pop_back();
                    ++sr.refused_corner_points;
                    with_corner = false;
                }
                // Nor do they meet each other (rays that cross fold the ladder).
                auto folded = [&] {
                    for (std::size_t u = 0; u < tris.size(); ++u) {
                        for (std::size_t w = u + 1; w < tris.size(); ++w) {
                            const std::array<Vec3, 3> qu = {at(tris[u][0]), at(tris[u][1]),
                                                            at(tris[u][2])},
                                                      qw = {at(tris[w][0]), at(tris[w][1]),
                                                            at(tris[w][2])};
                            if (degenerate(qu) || degenerate(qw)) return true;
                            if (meet_apart(qu, qw) || folds_onto(axis, qu, qw)) return true;
                        }
                    }
                    return false;
                };
                if (!std::all_of(tris.begin(), tris.end(), clear) || folded()) {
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
            // Open edges that cross a fault (a border wiggling across it): the curve there ends
            // on the edge, and between it and the ray of the edge's node short of the fault is
            // a wedge of nothing. A fan from the node past the fault to that ray closes it, so
            // that the curve runs on from the edge to the ray's end.
            std::vector<bool> closed(n, false);
            for (std::size_t i = 0; i < n; ++i) {
                const std::size_t j = (i + 1) % n;
                if (edge_on[i]) continue;
                const Vec3 a = m.point(m.from_vertex_handle(loop[i])),
                           b = m.point(m.to_vertex_handle(loop[i]));
                // The fault it crosses; failing that, a face of the domain (where a border
                // leaves the box beside a fault, the sliver between the last strip, the fault
                // and the face is closed the same way; beyond the face is cut off).
                int crossed = 0;
                bool found = false;
                Vec3 lo = a, hi = a;
                lo.minimize(b), hi.maximize(b);
                targets.near(lo, hi, [&](const Tri& t) {
                    if ((found && crossed >= 0) || t.surface == static_cast<int>(s)) return;
                    if (found && t.surface < 0) return;
                    const int oa = orientation(t.p[0], t.p[1], t.p[2], a),
                              ob = orientation(t.p[0], t.p[1], t.p[2], b);
                    if (oa * ob < 0 && segment_intersects_triangle(a, b, t.p[0], t.p[1], t.p[2])) {
                        crossed = t.surface;
                        found = true;
                    }
                });
                if (!found) continue;
                // The node short of the fault: its ray meets it (ahead of the border).
                auto reaches = [&](std::size_t q) {
                    return ray[q].hit && !ray[q].domain && ray[q].length > 0.0 &&
                           (crossed < 0 || ray[q].nearest == crossed);
                };
                // A node whose ray goes elsewhere (along the border, to a face of the domain)
                // but has made no strip: aimed at its nearest point of the fault instead, if
                // that is ahead of the border (the node past the fault has it behind).
                for (const std::size_t q : {i, j}) {
                    if (crossed < 0 || reaches(q) || ray[q].chain.size() > 1) continue;
                    const Vec3 xq = m.point(m.from_vertex_handle(loop[q]));
                    const auto c = project(crossed, xq, T);
                    const Vec3 d = outward(loop[(q + n - 1) % n]) + outward(loop[q]);
                    if (c && OpenMesh::dot(*c - xq, d) > 0.0 && leaves(q, *c - xq))
                        cast(q, *c - xq);
                }
                const bool at_i = reaches(i) && !reaches(j);
                if (!at_i && !(reaches(j) && !reaches(i))) continue;
                const std::size_t k = at_i ? i : j;
                std::vector<Vec3> chain;
                const Vec3 x = m.point(ray[k].chain[0]);
                // The fan's side along the ray goes past the fault by the overshoot (a run's
                // end stops on it: one more point then), or the curve would end on a node.
                bool extra = false;
                if (ray[k].chain.size() > 1) {
                    for (const VertexHandle v : ray[k].chain) chain.push_back(m.point(v));
                    const double le = std::max(local_edge(k), 1e-12);
                    const double len = ray[k].length + p.overshoot * le;
                    if (p.overshoot > 0.0 &&
                        (chain.back() - x).norm() < len - 0.25 * p.overshoot * le) {
                        chain.push_back(x + len * ray[k].dir);
                        extra = true;
                    }
                } else {
                    const double le = std::max(local_edge(k), 1e-12);
                    const double len = ray[k].length + p.overshoot * le;
                    const int steps = std::max(1, static_cast<int>(std::ceil(len / le - 1e-9)));
                    chain.push_back(x);
                    for (int r = 1; r <= steps; ++r)
                        chain.push_back(x + (len * r / steps) * ray[k].dir);
                }
                // The fan around the far node, oriented as the edge's face.
                const Vec3 far = at_i ? b : a;
                std::vector<std::array<Vec3, 3>> fan;
                for (std::size_t r = 0; r + 1 < chain.size(); ++r) {
                    fan.push_back(at_i ? std::array<Vec3, 3>{chain[r], far, chain[r + 1]}
                                       : std::array<Vec3, 3>{far, chain[r], chain[r + 1]});
                }
                // (Checked in space only: the fan reaches past the fault or out of the box, and
                // where it overlaps the surface seen along it, that part is cut off.)
                const bool ok = std::all_of(fan.begin(), fan.end(), [&](const auto& q) {
                    if (degenerate(q)) return false;
                    Vec3 qlo = q[0], qhi = q[0];
                    for (const Vec3& y : q) qlo.minimize(y), qhi.maximize(y);
                    const Vec3 pad(1e-6 * (qhi - qlo).norm());
                    bool free = true;
                    all.near(qlo - pad, qhi + pad, [&](const Tri& o) {
                        if (!free || o.surface == crossed ||
                            std::count(ray[k].targets.begin(), ray[k].targets.end(), o.surface) ||
                            std::count(ray[k].touched.begin(), ray[k].touched.end(), o.surface))
                            return;
                        if (meet_apart(q, o.p)) free = false;
                    });
                    return free;
                });
                if (!ok) {
                    ++sr.refused_crossing;
                    continue;
                }
                if (ray[k].chain.size() == 1 || extra) {
                    for (std::size_t c = ray[k].chain.size(); c < chain.size(); ++c)
                        ray[k].chain.push_back(surf.add_vertex(chain[c], next_node++));
                    ++sr.nodes_extended;
                    sr.longest_extension =
                        std::max(sr.longest_extension, (chain.back() - chain[0]).norm());
                }
                const VertexHandle vfar =
                    at_i ? m.to_vertex_handle(loop[i]) : m.from_vertex_handle(loop[i]);
                for (std::size_t r = 0; r + 1 < ray[k].chain.size(); ++r) {
                    const VertexHandle c0 = ray[k].chain[r], c1 = ray[k].chain[r + 1];
                    if (at_i) {
                        new_faces.emplace_back(c0, vfar, c1);
                    } else {
                        new_faces.emplace_back(vfar, c0, c1);
                    }
                    all.add(Tri{fan[r], static_cast<int>(s), -1});
                }
                closed[i] = true;
                ++sr.crossings_closed;
            }
            for (std::size_t i = 0; i < n; ++i) {
                if (!edge_on[i] && !closed[i] && !(ray[i].hit && ray[(i + 1) % n].hit)) {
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
                            {"notches_filled", s.notches_filled},
                            {"crossings_closed", s.crossings_closed},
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

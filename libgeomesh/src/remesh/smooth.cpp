// Node moves: tangential smoothing, springs for the edge lengths, moves along curves for the
// angles.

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

void Remesher::smooth_pass() {
    std::set<int> done;
    for (std::size_t si = 0; si < m_.surfaces.size(); ++si) {
        const int s = static_cast<int>(si);
        TriMesh& mesh = S(s).mesh;
        for (auto v : mesh.vertices()) {
            if (is_corner(s, v)) continue;
            const int nd = node(s, v);
            if (m_.links.is_linked(nd) && !done.insert(nd).second) continue;
            const Vec3 p = mesh.point(v);
            Vec3 target;
            bool feature = is_feature_vertex(s, v);
            int c = 0;
            std::vector<Vec3> nb;
            if (feature) {
                // Along the curve: halfway between the two neighbours on the same curve.
                for (auto h : mesh.voh_range(v)) {
                    if (is_feature_edge(s, h.edge()) && curve(s, h.edge()) > 0) {
                        if (c == 0) c = curve(s, h.edge());
                        if (curve(s, h.edge()) == c) nb.push_back(mesh.point(h.to()));
                    }
                }
                if (nb.size() != 2) continue;
                target = 0.5 * (nb[0] + nb[1]);
            } else if (!tangent_centroid(s, v, target)) {
                continue;
            }
            Vec3 q = p + p_.relaxation * (target - p);
            bool ok = false;
            // Moves of less than 1% of the spacing do not change the triangles' quality
            // and would only cost their checks.
            if ((q - p).norm() >= 0.01 * spacing(s, v)) {
                const double radius = (q - p).norm() + 1e-12;
                q = c > 0 ? ref_->onto_curve(c, q, radius) : ref_->onto_surface(s, q);
                // A curve node with a short or long edge: the move along the curve may also
                // be made for the lengths.
                ok = (q - p).sqrnorm() > 0.0 &&
                     move_improves(nd, q, feature ? Accept::angle_or_lengths : Accept::angle);
            }
            if (!ok && !feature) ok = spring_move(s, v, q);
            if (!ok && feature && c > 0) ok = curve_angle_move(nd, c, p, nb[0], nb[1], q);
            if (!ok) continue;
            move_node(m_, nd, q);
            commit_bounds();
            touch_node(nd);
            ++rep_.moves;
            audit("move", {nd});
        }
    }
}

bool Remesher::tangent_centroid(int s, VertexHandle v, Vec3& target) {
    const TriMesh& mesh = S(s).mesh;
    const Vec3 p = mesh.point(v);
    Vec3 acc(0.0), n(0.0);
    double area = 0.0;
    for (auto f : mesh.vf_range(v)) {
        auto it = mesh.cfv_iter(f);
        const Vec3 a = mesh.point(*it), b = mesh.point(*++it), c = mesh.point(*++it);
        const Vec3 cr = OpenMesh::cross(b - a, c - a);
        const double w = cr.norm();
        acc += w * (a + b + c) / 3.0;
        area += w;
        n += cr;
    }
    if (area <= 0.0 || n.norm() == 0.0) return false;
    n.normalize();
    target = acc / area;
    target -= OpenMesh::dot(target - p, n) * n;  // stay in the tangent plane
    return true;
}

void Remesher::angles_around(int nd, const Vec3& q, std::vector<double>& out) {
    out.clear();
    for (const NodeRef& r : m_.links.occurrences(nd)) {
        const TriMesh& mesh = S(r.surface).mesh;
        for (auto f : mesh.vf_range(r.vertex)) {
            std::array<Vec3, 3> n;
            int k = 0;
            for (auto w : mesh.fv_range(f)) {
                n[static_cast<std::size_t>(k++)] = w == r.vertex ? q : mesh.point(w);
            }
            out.push_back(std::min(min_angle_deg(n[0], n[1], n[2]), kGoodAngle));
        }
    }
    std::sort(out.begin(), out.end());
}

bool Remesher::better_angles(const std::vector<double>& a, const std::vector<double>& b) {
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
        if (a[i] > b[i] + 0.1) return true;
        if (a[i] < b[i] - 0.1) return false;
    }
    return false;
}

bool Remesher::curve_angle_move(
    int nd, int c, const Vec3& p, const Vec3& a, const Vec3& b, Vec3& q) {
    std::vector<double>& now = angles_now_;
    angles_around(nd, p, now);
    if (now.empty() || now.front() >= kGoodAngle) return false;
    const double la = (a - p).norm(), lb = (b - p).norm(), total = la + lb;
    if (!(la > 0.0 && lb > 0.0)) return false;
    double h = 0.0;
    for (const NodeRef& r : m_.links.occurrences(nd)) {
        h = std::max(h, spacing(r.surface, r.vertex));
    }
    if (!(h > 0.0)) return false;
    std::vector<double>& best = angles_best_;
    std::vector<double>& cand = angles_cand_;
    best = now;
    bool found = false;
    constexpr int kSteps = 16;
    for (int i = 1; i < kSteps; ++i) {
        // A point at arc length share i/kSteps from a along a-p-b, onto the input curve.
        const double t = total * i / kSteps;
        Vec3 x = t <= la ? a + (p - a) * (t / la) : p + (b - p) * ((t - la) / lb);
        if ((x - p).norm() < 0.01 * h) continue;
        x = ref_->onto_curve(c, x, (x - p).norm() + 1e-12);
        const double ea = (x - a).norm() / h, eb = (x - b).norm() / h;
        const double pa = la / h, pb = lb / h;
        // No curve edge pushed out of the band (or further out than it is).
        if ((ea < kLo && ea < pa) || (eb < kLo && eb < pb) || (ea > kHi && ea > pa) ||
            (eb > kHi && eb > pb))
            continue;
        angles_around(nd, x, cand);
        if (cand.front() >= now.front() - 1e-9 && better_angles(cand, best)) {
            best.swap(cand);
            q = x;
            found = true;
        }
    }
    return found && (q - p).sqrnorm() > 0.0 && move_improves(nd, q, Accept::angle);
}

bool Remesher::spring_move(int s, VertexHandle v, Vec3& q) {
    const TriMesh& mesh = S(s).mesh;
    const Vec3 p = mesh.point(v);
    if (edges_out_of_band(s, v, p) == 0) return false;
    Vec3 force(0.0), n(0.0);
    int k = 0;
    for (auto h : mesh.voh_range(v)) {
        const Vec3 d = mesh.point(h.to()) - p;
        const double l = d.norm(), hr = 0.5 * (spacing(s, v) + spacing(s, h.to()));
        if (l == 0.0) return false;
        force += ((l - hr) / l) * d;
        ++k;
    }
    if (k == 0) return false;
    for (auto f : mesh.vf_range(v)) n += mesh.calc_face_normal(f);
    if (n.norm() == 0.0) return false;
    n.normalize();
    Vec3 t = p + force / static_cast<double>(k);
    t -= OpenMesh::dot(t - p, n) * n;
    if ((t - p).norm() < 0.01 * spacing(s, v)) return false;
    q = ref_->onto_surface(s, t);
    return (q - p).sqrnorm() > 0.0 && move_improves(node(s, v), q, Accept::lengths);
}

int Remesher::edges_out_of_band(int s, VertexHandle v, const Vec3& at) {
    const TriMesh& mesh = S(s).mesh;
    int out = 0;
    for (auto h : mesh.voh_range(v)) {
        const double l =
            (mesh.point(h.to()) - at).norm() / (0.5 * (spacing(s, v) + spacing(s, h.to())));
        out += l < kLo || l > kHi;
    }
    return out;
}

bool Remesher::move_improves(int nd, const Vec3& q, Accept accept) {
    bool lengths = false;  // the move brings edges into the band
    if (accept != Accept::angle) {
        const auto& refs = m_.links.occurrences(nd);
        if (refs.size() == 1) {
            const int s = refs[0].surface;
            const VertexHandle v = refs[0].vertex;
            lengths = edges_out_of_band(s, v, q) < edges_out_of_band(s, v, S(s).mesh.point(v));
        }
        if (!lengths && accept == Accept::lengths) return false;
    }
    const MovedStar star = moved_star(nd, q);
    double before = 180.0, after = 180.0;
    for (std::size_t i = 0; i < star.old_tris.size(); ++i) {
        const std::array<Vec3, 3>& o = star.old_tris[i];
        const std::array<Vec3, 3>& n = star.new_tris[i];
        const Vec3 no = unit_normal(o[0], o[1], o[2]), nn = unit_normal(n[0], n[1], n[2]);
        if (nn.sqrnorm() == 0.0 || (no.sqrnorm() > 0.0 && OpenMesh::dot(no, nn) < cos_normal_))
            return false;
        before = std::min(before, min_angle_deg(o[0], o[1], o[2]));
        after = std::min(after, min_angle_deg(n[0], n[1], n[2]));
    }
    const bool angle_ok = accept != Accept::lengths && after >= before - 1e-9;
    if (!angle_ok && !(lengths && after >= std::min(before, kGoodAngle) - 1e-9)) return false;
    double h = 0.0;
    for (const NodeRef& r : m_.links.occurrences(nd)) h = std::max(h, spacing(r.surface, r.vertex));
    const auto& refs = m_.links.occurrences(nd);
    const double moved = refs.empty() ? std::numeric_limits<double>::infinity()
                                      : (S(refs[0].surface).mesh.point(refs[0].vertex) - q).norm();
    // A move keeps the faces' nodes and surfaces.
    return change_allowed("move", star.old_tris, star.nodes, star.surfaces, star.new_tris,
                          star.nodes, star.surfaces, star.replaced, deviation_tolerance(h), moved);
}

Remesher::MovedStar Remesher::moved_star(int nd, const Vec3& q) {
    MovedStar star;
    for (const NodeRef& r : m_.links.occurrences(nd)) {
        const TriMesh& mesh = S(r.surface).mesh;
        for (auto f : mesh.vf_range(r.vertex)) {
            std::array<Vec3, 3> o, n;
            std::array<int, 3> ids{};
            std::size_t k = 0;
            for (auto w : mesh.fv_range(f)) {
                o[k] = mesh.point(w);
                n[k] = w == r.vertex ? q : o[k];
                ids[k++] = node(r.surface, w);
            }
            star.old_tris.push_back(o);
            star.new_tris.push_back(n);
            star.nodes.push_back(ids);
            star.surfaces.push_back(r.surface);
            star.replaced.push_back(face_key(r.surface, f));
        }
    }
    std::sort(star.replaced.begin(), star.replaced.end());
    return star;
}

}  // namespace geomesh::remesh_detail

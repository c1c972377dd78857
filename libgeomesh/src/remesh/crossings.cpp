// The exact intersection checks of every change, and the diagnosis audit.

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>

#include "geomesh/core/analysis.h"
#include "geomesh/core/checks.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/topology_ops.h"
#include "geomesh/quality.h"
#include "remesh/remesher.h"

namespace geomesh::remesh_detail {

namespace {

// Separating-axis test in floating point: true when the convex hulls of the point sets a and b
// (segments or triangles) are certainly apart, by more than a small relative margin. Only when
// it cannot prove separation do the callers ask the exact predicates.
bool clearly_separated(const Vec3* a, int na, const Vec3* b, int nb) {
    Vec3 ea[3], eb[3];
    const int ka = na == 3 ? 3 : 1, kb = nb == 3 ? 3 : 1;
    for (int i = 0; i < ka; ++i) ea[i] = a[(i + 1) % na] - a[i];
    for (int i = 0; i < kb; ++i) eb[i] = b[(i + 1) % nb] - b[i];
    double scale2 = 0.0;
    for (int i = 0; i < ka; ++i) scale2 = std::max(scale2, ea[i].sqrnorm());
    for (int j = 0; j < kb; ++j) scale2 = std::max(scale2, eb[j].sqrnorm());
    const double ref =
        std::max({std::abs(a[0][0]), std::abs(a[0][1]), std::abs(a[0][2])}) + std::sqrt(scale2);
    const double margin = 1e-9 * ref;
    // Separated along `ax` (not normalised): the gap between the projections exceeds the margin.
    auto separates = [&](const Vec3& ax) {
        const double len2 = ax.sqrnorm();
        if (len2 <= 1e-24 * scale2 * scale2) return false;
        double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
        for (int i = 0; i < na; ++i) {
            const double d = OpenMesh::dot(a[i], ax);
            amin = std::min(amin, d);
            amax = std::max(amax, d);
        }
        for (int i = 0; i < nb; ++i) {
            const double d = OpenMesh::dot(b[i], ax);
            bmin = std::min(bmin, d);
            bmax = std::max(bmax, d);
        }
        const double gap = std::max(amin - bmax, bmin - amax);
        return gap > 0.0 && gap * gap > margin * margin * len2;
    };
    // Plane normals first (they separate most pairs), then in-plane axes (coplanar neighbours
    // on a flat surface), then the edge-edge axes.
    const Vec3 na_n = na == 3 ? OpenMesh::cross(ea[0], ea[1]) : Vec3(0.0);
    const Vec3 nb_n = nb == 3 ? OpenMesh::cross(eb[0], eb[1]) : Vec3(0.0);
    if (na == 3 && separates(na_n)) return true;
    if (nb == 3 && separates(nb_n)) return true;
    const Vec3 plane = na == 3 ? na_n : nb_n;
    for (int i = 0; i < ka; ++i) {
        if (separates(OpenMesh::cross(plane, ea[i]))) return true;
    }
    for (int j = 0; j < kb; ++j) {
        if (separates(OpenMesh::cross(plane, eb[j]))) return true;
    }
    for (int i = 0; i < ka; ++i) {
        for (int j = 0; j < kb; ++j) {
            if (separates(OpenMesh::cross(ea[i], eb[j]))) return true;
        }
    }
    return false;
}

}  // namespace

void Remesher::audit(const char* op, std::initializer_list<int> changed) {
    if (!p_.check_every_operation) return;
    std::vector<std::pair<int, FaceHandle>> fan;
    std::set<std::uint64_t> in_fan;
    for (int nd : changed) {
        for (const NodeRef& r : m_.links.occurrences(nd)) {
            for (auto f : S(r.surface).mesh.vf_range(r.vertex)) {
                if (in_fan.insert(face_key(r.surface, f)).second) fan.emplace_back(r.surface, f);
            }
        }
    }
    for (const auto& [s, f] : fan) {
        std::array<int, 3> tn;
        const std::array<Vec3, 3> t = corners(s, f, &tn);
        if (collinear(t[0], t[1], t[2])) continue;
        Box3 box;
        for (const Vec3& q : t) box.extend(q);
        for (std::uint64_t id : index_->query(box)) {
            const int os = static_cast<int>(id >> 32);
            const FaceHandle of(static_cast<int>(id & 0xffffffffu));
            if (id == face_key(s, f) || S(os).mesh.status(of).deleted()) continue;
            if (crossed_in_input(s, os)) continue;
            std::array<int, 3> on;
            const std::array<Vec3, 3> o = corners(os, of, &on);
            if (collinear(o[0], o[1], o[2]) || !triangles_meet(t, tn, o, on)) continue;
            int shared = 0;
            for (int a : tn) shared += std::count(on.begin(), on.end(), a);
            const std::string kind = std::string(op) + ": " +
                                     (s == os ? "same surface" : "other surface") + ", " +
                                     (in_fan.count(id) ? "both changed" : "one changed") + ", " +
                                     std::to_string(shared) + " shared nodes";
            if (rep_.first_crossings.size() < 20) {
                const Vec3 c = (t[0] + t[1] + t[2]) / 3.0;
                char where[128];
                std::snprintf(where, sizeof where, " at (%.3f, %.3f, %.3f)", c[0], c[1], c[2]);
                rep_.first_crossings.push_back(kind + " (" + S(s).name + " / " + S(os).name + ")" +
                                               where);
            }
            ++rep_.crossings_after_operation[kind];
            return;
        }
    }
}

bool Remesher::intersects(const std::vector<std::array<Vec3, 3>>& tris,
                          const std::vector<std::array<int, 3>>& nodes,
                          const std::vector<int>& surface,
                          const std::vector<std::array<Vec3, 3>>& old_tris,
                          const std::vector<std::array<int, 3>>& old_nodes,
                          const std::vector<std::uint64_t>& replaced) {
    for (const auto& t : tris) {
        if (collinear(t[0], t[1], t[2])) {
            refusal_kind_ = "a degenerate new face";
            return true;
        }
    }
    // One query for the whole neighbourhood, then each candidate against each new triangle.
    Box3 all;
    std::vector<Box3> boxes(tris.size());
    std::vector<PlaneSide> planes(tris.size());
    for (std::size_t t = 0; t < tris.size(); ++t) {
        for (const Vec3& q : tris[t]) boxes[t].extend(q);
        all.extend(boxes[t]);
        planes[t] = PlaneSide(tris[t][0], tris[t][1], tris[t][2]);
    }
    // The candidates with their stored boxes (inflated by slack_): a candidate whose stored
    // box touches no new triangle's box is settled before its corners are looked up.
    std::vector<std::pair<std::uint64_t, Box3>>& ids = candidates_;
    index_->query(all, ids);
    auto crossed_before = [&](const std::array<Vec3, 3>& o, const std::array<int, 3>& on) {
        for (std::size_t t = 0; t < old_tris.size(); ++t) {
            const auto& q = old_tris[t];
            if (!collinear(q[0], q[1], q[2]) && meet(q, old_nodes[t], o, on)) return true;
        }
        return false;
    };
    std::map<int, bool> crossed_here;  // surface -> the old neighbourhood crosses it
    auto excused = [&](int s, int other) {
        if (!crossed_in_input(s, other)) return false;
        auto [it, fresh] = crossed_here.emplace(other, false);
        if (!fresh) return it->second;
        for (const auto& [id, stored] : ids) {
            if (static_cast<int>(id >> 32) != other ||
                std::binary_search(replaced.begin(), replaced.end(), id)) {
                continue;
            }
            const FaceHandle f(static_cast<int>(id & 0xffffffffu));
            if (S(other).mesh.status(f).deleted()) continue;
            std::array<int, 3> on;
            const std::array<Vec3, 3> o = corners(other, f, &on);
            if (!collinear(o[0], o[1], o[2]) && crossed_before(o, on)) {
                return it->second = true;
            }
        }
        return false;
    };
    // The new triangles among themselves: the fans of a linked node in two surfaces change
    // together.
    for (std::size_t t = 0; t < tris.size(); ++t) {
        for (std::size_t u = t + 1; u < tris.size(); ++u) {
            if (!boxes[t].overlaps(boxes[u])) continue;
            if (meet(tris[t], nodes[t], planes[t], tris[u], nodes[u], planes[u]) &&
                !excused(surface[t], surface[u])) {
                refusal_kind_ = "new faces of two surfaces";
                if (surface[t] == surface[u]) refusal_kind_ = "new faces of one surface";
                return true;
            }
        }
    }
    for (const auto& [id, stored] : ids) {
        bool maybe = false;
        for (std::size_t t = 0; t < tris.size() && !maybe; ++t) maybe = boxes[t].overlaps(stored);
        if (!maybe) continue;
        if (std::binary_search(replaced.begin(), replaced.end(), id)) continue;
        const int s = static_cast<int>(id >> 32);
        const FaceHandle f(static_cast<int>(id & 0xffffffffu));
        if (S(s).mesh.status(f).deleted()) continue;
        std::array<int, 3> on;
        const std::array<Vec3, 3> o = corners(s, f, &on);
        Box3 obox;
        for (const Vec3& q : o) obox.extend(q);
        // The boxes first (most candidates of the neighbourhood's box touch no new face).
        bool near = false;
        for (std::size_t t = 0; t < tris.size() && !near; ++t) near = boxes[t].overlaps(obox);
        if (!near) continue;
        if (collinear(o[0], o[1], o[2])) continue;  // counted as degenerate, not decidable
        const PlaneSide oplane(o[0], o[1], o[2]);
        for (std::size_t t = 0; t < tris.size(); ++t) {
            if (!boxes[t].overlaps(obox)) continue;
            if (meet(tris[t], nodes[t], planes[t], o, on, oplane) && !excused(surface[t], s)) {
                int shared = 0;
                for (int a : nodes[t])
                    shared += static_cast<int>(std::count(on.begin(), on.end(), a));
                refusal_kind_ = std::string(s == surface[t] ? "a face of the same surface"
                                                            : "a face of another surface") +
                                (shared == 0   ? ""
                                 : shared == 1 ? " sharing a node"
                                               : " sharing an edge");
                return true;
            }
        }
    }
    return false;
}

namespace {

// Sorts the fan counter-clockwise about the axis a -> b, exactly (as identify_regions does);
// false when two faces lie in one half-plane (the order is not decided).
bool sort_fan(std::vector<FanFace>& fan, const Vec3& a, const Vec3& b) {
    std::vector<Vec3> c(fan.size());
    for (std::size_t i = 0; i < fan.size(); ++i) c[i] = fan[i].c;
    bool ties = false;
    const std::vector<std::size_t> idx = sort_about_axis(
        a, b, c, [](std::size_t i, std::size_t j) { return i < j; }, &ties);
    if (ties) return false;
    std::vector<FanFace> sorted;
    sorted.reserve(fan.size());
    for (const std::size_t i : idx) sorted.push_back(fan[i]);
    fan.swap(sorted);
    return true;
}

bool same_tag(const FanFace& x, const FanFace& y) {
    return x.surface == y.surface && x.forward == y.forward;
}

// Whether two sorted fans hold their faces' tags in the same cyclic order.
bool same_cycle(const std::vector<FanFace>& x, const std::vector<FanFace>& y) {
    const std::size_t n = x.size();
    for (std::size_t r = 0; r < n; ++r) {
        bool same = true;
        for (std::size_t i = 0; i < n && same; ++i) same = same_tag(x[i], y[(i + r) % n]);
        if (same) return true;
    }
    return false;
}

}  // namespace

bool fan_order_kept(std::vector<FanFace> before,
                    const Vec3& qu,
                    const Vec3& qv,
                    std::vector<FanFace> after,
                    const Vec3& pu,
                    const Vec3& pv) {
    if (before.size() != after.size() || before.empty()) return true;
    // An order undecided before (faces in one half-plane in the input) is not kept.
    if (!sort_fan(before, qu, qv)) return true;
    return sort_fan(after, pu, pv) && same_cycle(before, after);
}

std::vector<SideConflict> side_conflicts(const Model& m) {
    std::vector<SideConflict> out;
    if (m.regions.empty()) return out;
    std::map<int, std::array<int, 2>> region_of;  // patch -> region on its front, back
    for (const Region& r : m.regions) {
        for (const RegionSide& side : r.sides) {
            auto [it, fresh] = region_of.try_emplace(side.patch, std::array<int, 2>{-1, -1});
            (void)fresh;
            it->second[side.front ? 0 : 1] = r.id;
        }
    }
    auto region = [&](int patch, bool front) {
        const auto it = region_of.find(patch);
        return it == region_of.end() ? -1 : it->second[front ? 0 : 1];
    };
    std::vector<FanFace> fan;
    for (const auto& [key, refs] : m.links.shared_edges()) {
        const int a = static_cast<int>(key >> 32);
        fan.clear();
        Vec3 pa(0, 0, 0), pb(0, 0, 0);
        for (const EdgeRef& r : refs) {
            const Surface& s = m.surfaces[static_cast<std::size_t>(r.surface)];
            for (int k = 0; k < 2; ++k) {
                const HalfedgeHandle h = s.mesh.halfedge_handle(r.edge, k);
                if (s.mesh.is_boundary(h)) continue;
                const VertexHandle from = s.mesh.from_vertex_handle(h),
                                   to = s.mesh.to_vertex_handle(h);
                const bool ab = s.mesh.property(s.prop.node, from) == a;
                pa = s.mesh.point(ab ? from : to);
                pb = s.mesh.point(ab ? to : from);
                const FaceHandle f = s.mesh.face_handle(h);
                fan.push_back(
                    {r.surface, ab,
                     s.mesh.point(s.mesh.to_vertex_handle(s.mesh.next_halfedge_handle(h))),
                     s.mesh.property(s.prop.patch, f)});
            }
        }
        if (fan.size() < 2 || !sort_fan(fan, pa, pb)) continue;
        for (std::size_t i = 0; i < fan.size(); ++i) {
            const FanFace& f = fan[i];
            const FanFace& g = fan[(i + 1) % fan.size()];
            // The wedge after f (counter-clockwise) faces f's front when f runs a -> b, and g's
            // back when g does.
            const std::pair<int, bool> x(f.patch, f.forward), y(g.patch, !g.forward);
            const int rx = region(x.first, x.second), ry = region(y.first, y.second);
            if (rx < 0 || ry < 0 || rx == ry) continue;
            const bool swap = y < x;
            out.push_back({{swap ? y : x, swap ? x : y},
                           {swap ? g.surface : f.surface, swap ? f.surface : g.surface},
                           0.5 * (pa + pb)});
        }
    }
    return out;
}

bool Remesher::keeps_fans(const std::vector<std::array<Vec3, 3>>& old_tris,
                          const std::vector<std::array<int, 3>>& old_nodes,
                          const std::vector<int>& old_surface,
                          const std::vector<std::array<Vec3, 3>>& new_tris,
                          const std::vector<std::array<int, 3>>& new_nodes,
                          const std::vector<int>& new_surface,
                          const std::vector<std::uint64_t>& replaced,
                          const std::vector<std::pair<int, int>>& stand_in) {
    // A node on several surfaces (or one that stands for such nodes); only their edges can be
    // held by more than two faces.
    auto linked = [&](int n) {
        if (n >= 0 && m_.links.is_linked(n)) return true;
        for (const auto& [x, old] : stand_in) {
            if (x == n && m_.links.is_linked(old)) return true;
        }
        return false;
    };
    // The faces around (u, v), with u's and v's places: those of `tris` and the unchanged
    // faces of the mesh.
    auto fan_of = [&](int u, int v, const std::vector<std::array<Vec3, 3>>& tris,
                      const std::vector<std::array<int, 3>>& nodes, const std::vector<int>& surface,
                      std::vector<FanFace>& fan, Vec3& pu, Vec3& pv) {
        fan.clear();
        auto add = [&](int s, const std::array<Vec3, 3>& t, const std::array<int, 3>& tn) {
            for (std::size_t k = 0; k < 3; ++k) {
                const std::size_t k1 = (k + 1) % 3, k2 = (k + 2) % 3;
                if (tn[k] == u && tn[k1] == v) {
                    fan.push_back({s, true, t[k2]});
                    pu = t[k], pv = t[k1];
                } else if (tn[k] == v && tn[k1] == u) {
                    fan.push_back({s, false, t[k2]});
                    pu = t[k1], pv = t[k];
                }
            }
        };
        for (std::size_t i = 0; i < tris.size(); ++i) add(surface[i], tris[i], nodes[i]);
        if (u < 0 || v < 0) return;
        for (const NodeRef& r : m_.links.occurrences(u)) {
            const TriMesh& mesh = S(r.surface).mesh;
            for (auto f : mesh.vf_range(r.vertex)) {
                if (std::binary_search(replaced.begin(), replaced.end(), face_key(r.surface, f))) {
                    continue;
                }
                std::array<int, 3> tn;
                const std::array<Vec3, 3> t = corners(r.surface, f, &tn);
                add(r.surface, t, tn);
            }
        }
    };
    std::vector<std::pair<int, int>> edges;
    for (const auto& tn : new_nodes) {
        for (std::size_t k = 0; k < 3; ++k) {
            const int u = tn[k], v = tn[(k + 1) % 3];
            const std::pair<int, int> e(std::min(u, v), std::max(u, v));
            if (std::find(edges.begin(), edges.end(), e) == edges.end()) edges.push_back(e);
        }
    }
    std::vector<FanFace> after, before, tags_after, tags_before;
    auto by_tag = [](const FanFace& x, const FanFace& y) {
        return x.surface != y.surface ? x.surface < y.surface : x.forward < y.forward;
    };
    for (const auto& [u, v] : edges) {
        if (!linked(u) || !linked(v)) continue;
        Vec3 pu, pv;
        fan_of(u, v, new_tris, new_nodes, new_surface, after, pu, pv);
        if (after.size() < 3) continue;  // two faces have one cyclic order
        tags_after = after;
        std::sort(tags_after.begin(), tags_after.end(), by_tag);
        // The edge before: the same nodes, or one of them in place of a node that stands for
        // it (a split's new node for the split edge's ends, a collapse's node for the one it
        // absorbs); the first of these with the same faces' tags.
        std::vector<std::pair<int, int>> was;
        if (u >= 0 && v >= 0) was.emplace_back(u, v);
        for (const auto& [x, old] : stand_in) {
            if (x == u) was.emplace_back(old, v);
            if (x == v) was.emplace_back(u, old);
        }
        for (const auto& [bu, bv] : was) {
            if (bu == bv) continue;
            Vec3 qu, qv;
            fan_of(bu, bv, old_tris, old_nodes, old_surface, before, qu, qv);
            if (before.size() != after.size()) continue;
            tags_before = before;
            std::sort(tags_before.begin(), tags_before.end(), by_tag);
            bool same_tags = true;
            for (std::size_t i = 0; i < before.size() && same_tags; ++i) {
                same_tags = same_tag(tags_before[i], tags_after[i]);
            }
            if (!same_tags) continue;
            if (!fan_order_kept(before, qu, qv, after, pu, pv)) return false;
            break;
        }
    }
    return true;
}

bool Remesher::off_plane(const PlaneSide& a, const std::array<Vec3, 3>& b, unsigned shared_mask) {
    int side = 0;
    for (std::size_t k = 0; k < 3; ++k) {
        if (shared_mask & (1u << k)) continue;
        const int o = a(b[k]);
        if (o == 0 || (side != 0 && o != side)) return false;
        side = o;
    }
    return side != 0;
}

bool Remesher::meet(const std::array<Vec3, 3>& t,
                    const std::array<int, 3>& tn,
                    const std::array<Vec3, 3>& o,
                    const std::array<int, 3>& on) {
    return meet(t, tn, PlaneSide(t[0], t[1], t[2]), o, on, PlaneSide(o[0], o[1], o[2]));
}

bool Remesher::meet(const std::array<Vec3, 3>& t,
                    const std::array<int, 3>& tn,
                    const PlaneSide& tp,
                    const std::array<Vec3, 3>& o,
                    const std::array<int, 3>& on,
                    const PlaneSide& op) {
    int shared = 0, si = -1, sj = -1;
    unsigned tmask = 0, omask = 0;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            if (tn[static_cast<std::size_t>(i)] == on[static_cast<std::size_t>(j)]) {
                ++shared;
                si = i;
                sj = j;
                tmask |= 1u << i;
                omask |= 1u << j;
            }
        }
    }
    if (shared < 3 && (off_plane(tp, o, omask) || off_plane(op, t, tmask))) return false;
    if (shared == 0 && clearly_separated(t.data(), 3, o.data(), 3)) return false;
    if (shared == 1) {
        // They meet beyond the shared node iff an edge opposite it touches the other.
        const Vec3 seg_t[2] = {t[static_cast<std::size_t>((si + 1) % 3)],
                               t[static_cast<std::size_t>((si + 2) % 3)]};
        const Vec3 seg_o[2] = {o[static_cast<std::size_t>((sj + 1) % 3)],
                               o[static_cast<std::size_t>((sj + 2) % 3)]};
        if (clearly_separated(seg_t, 2, o.data(), 3) && clearly_separated(seg_o, 2, t.data(), 3)) {
            return false;
        }
    }
    return triangles_meet(t, tn, o, on);
}

}  // namespace geomesh::remesh_detail

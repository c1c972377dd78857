// The Hausdorff guard: every change keeps the input and the result close (see keeps_close).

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

bool Remesher::keeps_close(const std::vector<std::array<Vec3, 3>>& old_tris,
                           const std::vector<int>& old_surface,
                           const std::vector<std::array<Vec3, 3>>& new_tris,
                           const std::vector<int>& new_surface,
                           const std::vector<std::uint64_t>& replaced,
                           double tol,
                           double delta) {
    staged_.clear();
    if (!(tol > 0.0)) return true;
    for (std::size_t t = 0; t < new_tris.size(); ++t) {
        const auto& q = new_tris[t];
        if (!ref_->near_surface(new_surface[t], (q[0] + q[1] + q[2]) / 3.0, tol)) {
            ++rep_.refused_by_deviation;
            return false;
        }
    }
    if (!new_edges_keep_close(old_tris, old_surface, new_tris, new_surface, tol)) {
        ++rep_.refused_by_deviation;
        return false;
    }
    tol_max_ = std::max(tol_max_, tol);
    const double held2 = tol_max_ * tol_max_, tol2 = tol * tol;
    std::vector<Box3> old_boxes(old_tris.size());  // within tol_max_ of each old face
    for (std::size_t t = 0; t < old_tris.size(); ++t) {
        for (const Vec3& q : old_tris[t]) old_boxes[t].extend(q);
        old_boxes[t].inflate(tol_max_);
    }
    std::vector<Box3> new_boxes(new_tris.size());  // within tol of each new face
    for (std::size_t t = 0; t < new_tris.size(); ++t) {
        for (const Vec3& q : new_tris[t]) new_boxes[t].extend(q);
        new_boxes[t].inflate(tol);
    }
    auto d2 = [](const Vec3& q, const std::array<Vec3, 3>& t) {
        return (closest_on_triangle(q, t[0], t[1], t[2]).point - q).sqrnorm();
    };
    std::vector<int> surfaces(old_surface);
    std::sort(surfaces.begin(), surfaces.end());
    surfaces.erase(std::unique(surfaces.begin(), surfaces.end()), surfaces.end());
    bool ok = true;
    for (int sf : surfaces) {
        Box3 box;
        for (std::size_t t = 0; t < old_tris.size(); ++t) {
            if (old_surface[t] != sf) continue;
            for (const Vec3& q : old_tris[t]) box.extend(q);
        }
        box.inflate(tol_max_);
        ref_->for_samples(sf, box, [&](std::uint32_t sample, const Vec3& q) {
            if (!ok) return;
            if (bound_[sample] + delta <= tol) {
                staged_.emplace_back(sample, bound_[sample] + delta);
                return;
            }
            // Most samples are close to a new face: that settles them.
            for (std::size_t t = 0; t < new_tris.size(); ++t) {
                if (new_surface[t] == sf && new_boxes[t].contains(q)) {
                    const double d = d2(q, new_tris[t]);
                    if (d <= tol2) {
                        staged_.emplace_back(sample, std::sqrt(d));
                        return;
                    }
                }
            }
            double before = std::numeric_limits<double>::infinity();
            for (std::size_t t = 0; t < old_tris.size() && before > tol2; ++t) {
                if (old_surface[t] == sf && old_boxes[t].contains(q)) {
                    before = std::min(before, d2(q, old_tris[t]));
                }
            }
            if (before > held2) return;  // faces that do not change hold it
            const double allowed2 = std::max(tol2, before);
            if (allowed2 > tol2) {
                for (std::size_t t = 0; t < new_tris.size(); ++t) {
                    if (new_surface[t] != sf) continue;
                    const double d = d2(q, new_tris[t]);
                    if (d <= allowed2) {
                        staged_.emplace_back(sample, std::sqrt(d));
                        return;
                    }
                }
            }
            Box3 near;
            near.extend(q);
            near.inflate(std::sqrt(allowed2));
            const TriMesh& mesh = S(sf).mesh;
            for (std::uint64_t id : index_->query(near)) {
                if (static_cast<int>(id >> 32) != sf ||
                    std::binary_search(replaced.begin(), replaced.end(), id)) {
                    continue;
                }
                const FaceHandle f(static_cast<int>(id & 0xffffffffu));
                if (mesh.status(f).deleted()) continue;
                std::array<Vec3, 3> o;
                int k = 0;
                for (auto v : mesh.fv_range(f)) o[static_cast<std::size_t>(k++)] = mesh.point(v);
                const double d = d2(q, o);
                if (d <= allowed2) {
                    staged_.emplace_back(sample, std::sqrt(d));
                    return;
                }
            }
            ok = false;
        });
        if (!ok) {
            ++rep_.refused_by_deviation;
            staged_.clear();
            return false;
        }
    }
    return true;
}

bool Remesher::new_edges_keep_close(const std::vector<std::array<Vec3, 3>>& old_tris,
                                    const std::vector<int>& old_surface,
                                    const std::vector<std::array<Vec3, 3>>& new_tris,
                                    const std::vector<int>& new_surface,
                                    double tol) {
    using Edge = NewEdge;
    auto& edges = edge_scratch_;
    edges.clear();
    auto find = [&](const Vec3& a, const Vec3& b, int sf) -> Edge* {
        for (Edge& e : edges) {
            if (e.surface == sf && ((e.a == a && e.b == b) || (e.a == b && e.b == a))) return &e;
        }
        return nullptr;
    };
    for (std::size_t t = 0; t < new_tris.size(); ++t) {
        for (int k = 0; k < 3; ++k) {
            const Vec3& a = new_tris[t][static_cast<std::size_t>(k)];
            const Vec3& b = new_tris[t][static_cast<std::size_t>((k + 1) % 3)];
            if (Edge* e = find(a, b, new_surface[t])) {
                ++e->faces;
            } else {
                edges.push_back({a, b, new_surface[t], 1});
            }
        }
    }
    for (std::size_t t = 0; t < old_tris.size(); ++t) {
        for (int k = 0; k < 3; ++k) {
            if (Edge* e =
                    find(old_tris[t][static_cast<std::size_t>(k)],
                         old_tris[t][static_cast<std::size_t>((k + 1) % 3)], old_surface[t])) {
                e->faces = 0;  // not new
            }
        }
    }
    for (const Edge& e : edges) {
        if (e.faces == 0) continue;
        if (e.faces > 1) {
            for (double t : {0.25, 0.5, 0.75}) {
                if (!ref_->near_surface(e.surface, e.a + (e.b - e.a) * t, tol)) return false;
            }
            continue;
        }
        // Every point within tol - d of a point at distance d is within tol: walk the edge
        // from one end, each point placed where what is proven ends.
        const double len = (e.b - e.a).norm();
        const int most = 4 * static_cast<int>(std::min(len / tol, 1e4)) + 16;
        double proven = 0.0;
        for (int k = 0;; ++k) {
            const double at = std::min(proven, len);
            const Vec3 x = len > 0.0 ? e.a + (e.b - e.a) * (at / len) : e.a;
            const double d = ref_->distance_below(e.surface, x, tol);
            if (!(d < tol) || k > most) return false;  // too far, or too close to tell
            proven = at + (tol - d);
            if (proven >= len) break;
        }
    }
    return true;
}

void Remesher::commit_bounds() {
    for (const auto& [id, u] : staged_) bound_[id] = u;
    staged_.clear();
}

}  // namespace geomesh::remesh_detail

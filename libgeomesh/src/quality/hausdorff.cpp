// The Hausdorff distance between two surface models, as gm-quality --reference and gm-remesh's
// report measure it.
//
// Sampling alone gives a lower bound: the largest distance can lie anywhere on a face (over a
// notch of the other surface's border, along an edge cutting across it), between any two
// samples. So with a density the faces are also refined, branch and bound, until the largest
// distance is known within a relative tolerance: each piece of a face gets an upper bound of the
// distance of all its points, and only pieces whose bound exceeds what has been found are
// split. Two bounds, both exact consequences of the geometry:
// - the distance to a set is 1-Lipschitz: d(x) <= d(m) + |x - m| for the piece's centroid m;
// - the distance to one triangle T is a convex function, so over a piece it is at most its
//   largest value at the piece's corners: d(x) <= dist(x, T) <= max_i dist(p_i, T), for any T
//   (tried: the triangles nearest the corners and the centroid).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/remesh.h"

namespace geomesh {
namespace {

using Tri = std::array<Vec3, 3>;

struct OneWay {
    double lower = -1.0;  // squared: the largest distance found, at a point
    Vec3 at{0.0, 0.0, 0.0};
    const Surface* surface = nullptr;
    double upper = 0.0;  // not squared: no point of `from` is farther (when certified)
};

// The largest squared distance of the corners of piece p to triangle t of `grid` (the convex
// bound of the piece's distance to it); the corners' hits h give it for a corner whose nearest
// triangle t is.
double corners_to(const TriangleGrid& grid,
                  const Tri& p,
                  const std::array<TriangleGrid::Hit, 3>& h,
                  std::uint32_t t) {
    const Tri& o = grid.triangle(t);
    double worst = 0.0;
    for (std::size_t k = 0; k < 3; ++k) {
        const Vec3& q = p[k];
        worst =
            std::max(worst, h[k].triangle == t
                                ? h[k].distance2
                                : (closest_on_triangle(q, o[0], o[1], o[2]).point - q).sqrnorm());
    }
    return worst;
}

// The convex bound alone, with the triangles nearest the corners of piece p (hits h).
double corner_bound(const TriangleGrid& grid,
                    const Tri& p,
                    const std::array<TriangleGrid::Hit, 3>& h) {
    double out = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < 3; ++k) {
        if (k > 0 &&
            (h[k].triangle == h[0].triangle || (k == 2 && h[2].triangle == h[1].triangle))) {
            continue;  // the same triangle again
        }
        out = std::min(out, corners_to(grid, p, h, h[k].triangle));
    }
    return std::sqrt(out);
}

// An upper bound of the distance to `grid` of every point of piece p, from the hits of its
// corners (h) and of its centroid m (hm): the smaller of the Lipschitz bound from the centroid
// and the convex bounds with the corners' triangles (`corners`: corner_bound()'s) and the
// centroid's.
double piece_bound(const TriangleGrid& grid,
                   const Tri& p,
                   const std::array<TriangleGrid::Hit, 3>& h,
                   double corners,
                   const Vec3& m,
                   const TriangleGrid::Hit& hm) {
    double r = 0.0;
    for (const Vec3& q : p) r = std::max(r, (q - m).norm());
    return std::min(
        {std::sqrt(hm.distance2) + r, corners, std::sqrt(corners_to(grid, p, h, hm.triangle))});
}

class Bounder {
public:
    Bounder(const TriangleGrid& grid, double rel_tol, double abs_tol, OneWay& out)
        : grid_(grid), rel_tol_(rel_tol), abs_tol_(abs_tol), out_(out) {}

    // Pieces whose bound is below `floor` are not refined further (their bound still counts).
    void set_floor(double floor) { floor_ = floor; }

    TriangleGrid::Hit hit(const Surface* s, const Vec3& p) {
        TriangleGrid::Hit h = grid_.closest(p);
        if (h.distance2 > out_.lower) {
            out_.lower = h.distance2;
            out_.at = p;
            out_.surface = s;
        }
        return h;
    }

    // Refines face p, the piece of largest bound first, until every piece's bound is within
    // the tolerance of the largest distance found, or `budget` pieces were looked at; the
    // bounds of the pieces left go into out_.upper.
    void refine_face(const Surface* s, const Tri& p, std::size_t budget) {
        std::vector<Piece> heap;
        auto push = [&](const Tri& q, const std::array<TriangleGrid::Hit, 3>& h) {
            Piece piece{q, h, bound(s, q, h)};
            if (piece.bound <= threshold()) {
                out_.upper = std::max(out_.upper, piece.bound);
                return;
            }
            heap.push_back(piece);
            std::push_heap(heap.begin(), heap.end());
        };
        push(p, {hit(s, p[0]), hit(s, p[1]), hit(s, p[2])});
        for (std::size_t looked = 1; !heap.empty(); looked += 4) {
            std::pop_heap(heap.begin(), heap.end());
            const Piece top = heap.back();
            heap.pop_back();
            if (top.bound <= threshold() || looked > budget) {
                out_.upper = std::max(out_.upper, top.bound);  // the largest bound left
                for (const Piece& q : heap) out_.upper = std::max(out_.upper, q.bound);
                return;
            }
            const Tri& q = top.corners;
            const auto& h = top.hits;
            const Vec3 a = (q[0] + q[1]) * 0.5, b = (q[1] + q[2]) * 0.5, c = (q[2] + q[0]) * 0.5;
            const TriangleGrid::Hit ha = hit(s, a), hb = hit(s, b), hc = hit(s, c);
            push({q[0], a, c}, {h[0], ha, hc});
            push({a, q[1], b}, {ha, h[1], hb});
            push({c, b, q[2]}, {hc, hb, h[2]});
            push({a, b, c}, {ha, hb, hc});
        }
    }

private:
    struct Piece {
        Tri corners;
        std::array<TriangleGrid::Hit, 3> hits;
        double bound;
        bool operator<(const Piece& o) const { return bound < o.bound; }
    };

    // An upper bound of the distance of every point of piece p (corner hits h).
    double bound(const Surface* s, const Tri& p, const std::array<TriangleGrid::Hit, 3>& h) {
        const Vec3 m = (p[0] + p[1] + p[2]) / 3.0;
        return piece_bound(grid_, p, h, corner_bound(grid_, p, h), m, hit(s, m));
    }

    double threshold() const {
        return std::max(std::sqrt(std::max(out_.lower, 0.0)) * (1.0 + rel_tol_), floor_) + abs_tol_;
    }

    const TriangleGrid& grid_;
    double rel_tol_, abs_tol_;
    double floor_ = 0.0;
    OneWay& out_;
};

// Largest distance from the points of `from` to the triangles of `to`, and where it is: the
// nodes and face centroids (density 0), or also every face on a barycentric grid of step the
// median edge / density, its edges included, and then (rel_tol > 0) refined until certified.
OneWay one_way_distance(const std::vector<const Surface*>& from,
                        const std::vector<const Surface*>& to,
                        int density,
                        double rel_tol) {
    OneWay out;
    std::vector<Tri> tris;
    Box3 all;
    for (const Surface* s : to) {
        for (auto f : s->mesh.faces()) {
            auto it = s->mesh.cfv_iter(f);
            const Vec3 p = s->mesh.point(*it), q = s->mesh.point(*++it), r = s->mesh.point(*++it);
            if (!collinear(p, q, r)) tris.push_back({p, q, r});
            all.extend(p);
            all.extend(q);
            all.extend(r);
        }
    }
    if (tris.empty()) {
        out.upper = std::numeric_limits<double>::infinity();
        return out;
    }
    const TriangleGrid grid(std::move(tris));
    for (const Surface* s : from) {
        for (auto v : s->mesh.vertices()) {
            const Vec3 p = s->mesh.point(v);
            all.extend(p);
        }
    }
    // Distances below this are zero for the bound (the same point, up to rounding).
    const double abs_tol = 1e-9 * std::max((all.hi - all.lo).norm(), 1e-300);
    Bounder bounder(grid, rel_tol, abs_tol, out);
    for (const Surface* s : from) {
        for (auto v : s->mesh.vertices()) bounder.hit(s, s->mesh.point(v));
        for (auto f : s->mesh.faces()) bounder.hit(s, s->mesh.calc_face_centroid(f));
    }
    if (density <= 0) {
        out.upper = std::numeric_limits<double>::infinity();  // sampled, not bounded
        return out;
    }
    std::vector<double> len;
    for (const Surface* s : from)
        for (auto e : s->mesh.edges()) len.push_back(s->mesh.calc_edge_length(e));
    if (len.empty()) return out;
    std::nth_element(len.begin(), len.begin() + static_cast<std::ptrdiff_t>(len.size() / 2),
                     len.end());
    const double median = len[len.size() / 2];
    const double step = median / density;
    for (const Surface* s : from) {
        for (auto f : s->mesh.faces()) {
            auto it = s->mesh.cfv_iter(f);
            const Vec3 a = s->mesh.point(*it), b = s->mesh.point(*++it), c = s->mesh.point(*++it);
            const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
            const int n =
                std::clamp(static_cast<int>(std::ceil(longest / std::max(step, 1e-300))), 1, 256);
            for (int i = 0; i <= n; ++i) {
                for (int j = 0; i + j <= n; ++j) {
                    bounder.hit(s, a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
                }
            }
        }
    }
    if (!(rel_tol > 0.0)) {
        out.upper = std::numeric_limits<double>::infinity();
        return out;
    }
    // Now that the grid has found nearly the largest distance, each face is refined where its
    // bound exceeds it (the faces farthest first would not change the result, only the work).
    // Where the distance is 0 or nearly (coplanar surfaces, a surface against itself) no
    // relative tolerance can be met, so refinement also stops at rel_tol x the median edge: the
    // bound is still a bound, only not within rel_tol of a zero distance (without this floor,
    // Claudius at 100 m took 116 s, its box faces coplanar with the input's; 18 s with it).
    bounder.set_floor(rel_tol * median);
    for (const Surface* s : from) {
        for (auto f : s->mesh.faces()) {
            auto it = s->mesh.cfv_iter(f);
            const Tri p{s->mesh.point(*it), s->mesh.point(*++it), s->mesh.point(*++it)};
            const double longest =
                std::max({(p[1] - p[0]).norm(), (p[2] - p[1]).norm(), (p[0] - p[2]).norm()});
            const double n = std::clamp(std::ceil(longest / std::max(step, 1e-300)), 1.0, 128.0);
            bounder.refine_face(s, p, static_cast<std::size_t>(256.0 * n * n));
        }
    }
    out.upper = std::max(out.upper, std::sqrt(std::max(out.lower, 0.0)));
    return out;
}

std::vector<const Surface*> all_surfaces(const Model& m) {
    std::vector<const Surface*> out;
    for (const Surface& s : m.surfaces) out.push_back(&s);
    return out;
}

HausdorffSample both_ways(const std::vector<const Surface*>& a,
                          const std::vector<const Surface*>& b,
                          int density,
                          double rel_tol) {
    const OneWay ab = one_way_distance(a, b, density, rel_tol);
    const OneWay ba = one_way_distance(b, a, density, rel_tol);
    const bool first = !(ba.lower > ab.lower);
    const OneWay& w = first ? ab : ba;
    HausdorffSample out;
    out.distance = std::sqrt(std::max(w.lower, 0.0));
    out.at = w.at;
    out.surface = w.surface ? w.surface->name : std::string();
    out.from_first = first;
    out.upper = std::max(ab.upper, ba.upper);
    return out;
}
}  // namespace

HausdorffSample hausdorff_sample(const Model& a, const Model& b, int density, double rel_tol) {
    return both_ways(all_surfaces(a), all_surfaces(b), density, rel_tol);
}

double hausdorff_distance(const Model& a, const Model& b) {
    return hausdorff_sample(a, b, 0, 0.0).distance;
}

std::vector<HausdorffSample> hausdorff_by_surface(const Model& a,
                                                  const Model& b,
                                                  int density,
                                                  double rel_tol) {
    std::vector<HausdorffSample> out;
    for (const Surface& s : a.surfaces) {
        const int j = b.find_surface(s.name);
        if (j < 0) {
            HausdorffSample none;
            none.distance = -1.0;
            out.push_back(none);
            continue;
        }
        out.push_back(
            both_ways({&s}, {&b.surfaces[static_cast<std::size_t>(j)]}, density, rel_tol));
    }
    return out;
}

std::vector<FarPoint> points_beyond(const std::vector<std::array<Vec3, 3>>& from,
                                    const std::vector<double>& tol,
                                    const TriangleGrid& to,
                                    std::size_t budget,
                                    double slack,
                                    double* upper) {
    std::vector<FarPoint> out;
    if (to.size() == 0) {  // nothing to be near: nothing is proven
        for (std::size_t i = 0; i < from.size(); ++i) {
            FarPoint far;
            far.triangle = static_cast<std::uint32_t>(i);
            far.at = (from[i][0] + from[i][1] + from[i][2]) / 3.0;
            far.distance = far.bound = std::numeric_limits<double>::infinity();
            far.unsettled = true;
            out.push_back(far);
        }
        if (upper && !from.empty()) *upper = std::numeric_limits<double>::infinity();
        return out;
    }
    struct Piece {
        Tri corners;
        std::array<TriangleGrid::Hit, 3> hits;
        Vec3 centre;
        double bound;
        bool operator<(const Piece& o) const { return bound < o.bound; }
    };
    std::vector<Piece> heap;
    for (std::size_t i = 0; i < from.size(); ++i) {
        const double t = tol[i], settled = tol[i] * (1.0 + slack);
        // A triangle far larger than the tolerance (an input's box face of kilometres, against
        // a result of hundreds of metres) needs pieces in proportion to its area.
        const Tri& p0 = from[i];
        const double area = 0.5 * OpenMesh::cross(p0[1] - p0[0], p0[2] - p0[0]).norm();
        const double scaled = t > 0.0 ? 8.0 * area / (t * t) : 0.0;
        const std::size_t most =
            std::max(budget, static_cast<std::size_t>(std::min(scaled, 16.0 * double(budget))));
        FarPoint far;
        far.triangle = static_cast<std::uint32_t>(i);
        double found2 = -1.0;
        double proven_bound = 0.0;  // the largest bound of this triangle's pieces settled
        auto hit = [&](const Vec3& p) {
            const TriangleGrid::Hit h = to.closest(p);
            if (h.distance2 > found2) found2 = h.distance2, far.at = p;
            return h;
        };
        heap.clear();
        auto push = [&](const Tri& q, const std::array<TriangleGrid::Hit, 3>& h) {
            const Vec3 m = (q[0] + q[1] + q[2]) / 3.0;
            // The convex bound from the corners' own triangles first: it settles most pieces
            // without a search for the centroid.
            double b = corner_bound(to, q, h);
            if (!(b <= settled)) b = piece_bound(to, q, h, b, m, hit(m));
            if (b <= settled) {  // proven
                proven_bound = std::max(proven_bound, b);
                if (upper) *upper = std::max(*upper, b);
                return;
            }
            heap.push_back({q, h, m, b});
            std::push_heap(heap.begin(), heap.end());
        };
        const Tri& p = from[i];
        push(p, {hit(p[0]), hit(p[1]), hit(p[2])});
        std::size_t looked = 1;
        while (!heap.empty()) {
            if (found2 > t * t) {
                // Beyond: go on to the farthest point, within the slack.
                if (heap.front().bound <= std::sqrt(found2) * (1.0 + slack) || looked > most) {
                    far.bound = heap.front().bound;
                    break;
                }
            } else if (looked > most) {  // neither proven nor disproven: the piece of largest
                far.unsettled = true;    // bound
                far.at = heap.front().centre;
                far.bound = heap.front().bound;
                if (upper) *upper = std::max(*upper, heap.front().bound);
                break;
            }
            std::pop_heap(heap.begin(), heap.end());
            const Piece top = heap.back();
            heap.pop_back();
            // Cut in two across an edge. Where the ends of an edge are nearest to two different
            // triangles of `to`, the longest such edge, at the point as far from both: each half
            // then has its corners near one triangle, and the convex bound settles it (a piece
            // across the edge between two faces of `to` would otherwise be halved until the
            // Lipschitz bound alone does). Else the longest edge at its midpoint: a sliver (the
            // input's can be kilometres long and metres wide) is cut along its length only.
            const Tri& q = top.corners;
            const auto& h = top.hits;
            std::size_t k = 3, kl = 0;
            double longest = -1.0, longest_split = -1.0;
            for (std::size_t e = 0; e < 3; ++e) {
                const double l = (q[(e + 1) % 3] - q[e]).sqrnorm();
                if (l > longest) longest = l, kl = e;
                if (h[e].triangle != h[(e + 1) % 3].triangle && l > longest_split) {
                    longest_split = l, k = e;
                }
            }
            double at = 0.5;
            // Only when that edge is not much shorter than the longest (else a sliver would be
            // cut across, not along).
            if (k < 3 && 4.0 * longest_split >= longest) {
                const Tri& ta = to.triangle(h[k].triangle);
                const Tri& tb = to.triangle(h[(k + 1) % 3].triangle);
                auto gap = [&](double u) {  // d(x, ta)^2 - d(x, tb)^2 at x(u)
                    const Vec3 x = q[k] + (q[(k + 1) % 3] - q[k]) * u;
                    return (closest_on_triangle(x, ta[0], ta[1], ta[2]).point - x).sqrnorm() -
                           (closest_on_triangle(x, tb[0], tb[1], tb[2]).point - x).sqrnorm();
                };
                double lo = 0.0, hi = 1.0;
                if (gap(lo) <= 0.0 && gap(hi) >= 0.0) {
                    for (int it = 0; it < 8; ++it) {
                        const double mid = 0.5 * (lo + hi);
                        (gap(mid) <= 0.0 ? lo : hi) = mid;
                    }
                    at = std::clamp(0.5 * (lo + hi), 0.05, 0.95);
                }
            } else {
                k = kl;
            }
            const std::size_t k1 = (k + 1) % 3, k2 = (k + 2) % 3;
            const Vec3 mid = q[k] + (q[k1] - q[k]) * at;
            const TriangleGrid::Hit hm = hit(mid);
            push({q[k], mid, q[k2]}, {h[k], hm, h[k2]});
            push({mid, q[k1], q[k2]}, {hm, h[k1], h[k2]});
            looked += 2;
        }
        if (found2 > t * t || far.unsettled) {
            far.distance = std::sqrt(std::max(found2, 0.0));
            far.bound = std::max({far.bound, far.distance, proven_bound});
            out.push_back(far);
        }
    }
    return out;
}

}  // namespace geomesh

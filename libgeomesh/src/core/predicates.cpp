#include "geomesh/core/predicates.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

namespace geomesh {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
K::Point_3 P(const Vec3& v) { return K::Point_3(v[0], v[1], v[2]); }
}  // namespace

bool collinear(const Vec3& a, const Vec3& b, const Vec3& c) {
    return CGAL::collinear(P(a), P(b), P(c));
}

int orientation(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    return static_cast<int>(CGAL::orientation(P(a), P(b), P(c), P(d)));
}

int orientation_xy(const Vec3& a, const Vec3& b, const Vec3& c) {
    return static_cast<int>(
        CGAL::orientation(K::Point_2(a[0], a[1]), K::Point_2(b[0], b[1]), K::Point_2(c[0], c[1])));
}

bool triangles_intersect(const Vec3& a0,
                         const Vec3& a1,
                         const Vec3& a2,
                         const Vec3& b0,
                         const Vec3& b1,
                         const Vec3& b2) {
    return CGAL::do_intersect(K::Triangle_3(P(a0), P(a1), P(a2)),
                              K::Triangle_3(P(b0), P(b1), P(b2)));
}

bool segment_intersects_triangle(
    const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
    return CGAL::do_intersect(K::Segment_3(P(p), P(q)), K::Triangle_3(P(a), P(b), P(c)));
}

bool coplanar_same_side(const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s) {
    return CGAL::coplanar_orientation(P(p), P(q), P(r), P(s)) == CGAL::POSITIVE;
}

std::vector<std::size_t> sort_about_axis(
    const Vec3& a,
    const Vec3& b,
    const std::vector<Vec3>& c,
    const std::function<bool(std::size_t, std::size_t)>& tie_less,
    bool* ties) {
    std::vector<std::size_t> idx(c.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    bool tie = false;
    if (!c.empty()) {
        // 0: c[0]'s half-plane, 2: the opposite one, 1 and 3: the open half-spaces between.
        const Vec3& c0 = c[0];
        std::vector<int> half(c.size());
        for (std::size_t i = 0; i < c.size(); ++i) {
            const int o = orientation(a, b, c0, c[i]);
            half[i] = o > 0 ? 1 : o < 0 ? 3 : coplanar_same_side(a, b, c0, c[i]) ? 0 : 2;
        }
        std::sort(idx.begin(), idx.end(), [&](std::size_t i, std::size_t j) {
            if (half[i] != half[j]) return half[i] < half[j];
            if (i == j) return false;
            if (half[i] == 1 || half[i] == 3) {
                const int o = orientation(a, b, c[i], c[j]);
                if (o != 0) return o > 0;
            }
            tie = true;
            return tie_less(i, j);
        });
    }
    if (ties) *ties = tie;
    return idx;
}

}  // namespace geomesh

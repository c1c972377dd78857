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

}  // namespace geomesh

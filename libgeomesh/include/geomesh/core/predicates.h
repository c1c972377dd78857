#pragma once
/// \file predicates.h
/// Exact geometric predicates on double coordinates (CGAL's exact-predicates kernel behind a
/// plain interface, so that CGAL headers stay out of widely included files).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <vector>

#include "geomesh/core/mesh.h"

namespace geomesh {

/// True when a, b, c are exactly collinear (a zero-area triangle).
bool collinear(const Vec3& a, const Vec3& b, const Vec3& c);

/// Sign of the orientation of d with respect to the plane (a, b, c): +1, 0 or -1
/// (CGAL::orientation: positive when d lies on the side the normal (b - a) x (c - a) points
/// to, from where a, b, c appear counter-clockwise).
int orientation(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

/// Sign of the orientation of the projections of a, b, c onto the horizontal plane: +1 when they
/// run counter-clockwise seen from +z, 0 when collinear there, -1 otherwise.
int orientation_xy(const Vec3& a, const Vec3& b, const Vec3& c);

/// Whether two triangles intersect (exactly; closed triangles). \pre neither is degenerate.
bool triangles_intersect(
    const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0, const Vec3& b1, const Vec3& b2);

/// Whether segment (p, q) intersects triangle (a, b, c). \pre the triangle is not degenerate.
bool segment_intersects_triangle(
    const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c);

/// In the plane of coplanar triangles sharing edge (p, q): whether r and s lie on the same side
/// of the line pq (CGAL::coplanar_orientation). \pre p, q, r, s coplanar.
bool coplanar_same_side(const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s);

/// The indices of the points `c` sorted counter-clockwise about the axis a -> b (right hand),
/// exactly, from the half-plane of c[0]. Points in one half-plane (at the same angle about the
/// axis) are ordered by `tie_less`; `ties`, when given, tells whether there were any.
std::vector<std::size_t> sort_about_axis(
    const Vec3& a,
    const Vec3& b,
    const std::vector<Vec3>& c,
    const std::function<bool(std::size_t, std::size_t)>& tie_less,
    bool* ties = nullptr);

/// The exact orientation of many points against one plane (a, b, c), as orientation(a, b, c, d)
/// gives it: what depends on the plane alone is computed once, a floating-point filter settles
/// most points (the determinant and its error bound as in CGAL's static filter for
/// Orientation_3, with twice its bound), and the rest go to the exact predicate.
class PlaneSide {
public:
    PlaneSide() = default;
    PlaneSide(const Vec3& a, const Vec3& b, const Vec3& c) : a_(a), b_(b), c_(c) {
        const Vec3 u = b - a, v = c - a;
        n_ = Vec3(u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]);
        for (int i = 0; i < 3; ++i) m_[i] = std::max(std::abs(u[i]), std::abs(v[i]));
    }
    /// +1, 0 or -1: the side of the plane d lies on (exact).
    int operator()(const Vec3& d) const {
        const Vec3 w = d - a_;
        const double mx = std::max(m_[0], std::abs(w[0])), my = std::max(m_[1], std::abs(w[1])),
                     mz = std::max(m_[2], std::abs(w[2]));
        const double lo = std::min({mx, my, mz}), hi = std::max({mx, my, mz});
        // All differences along one axis zero (an axis-aligned plane and a point on it): a zero
        // column, the determinant is exactly 0.
        if (lo == 0.0) return 0;
        if (lo > 1e-97 && hi < 1e102) {  // no underflow or overflow in the bound
            const double det = n_[0] * w[0] + n_[1] * w[1] + n_[2] * w[2];
            const double eps = 1.0222e-14 * mx * my * mz;
            if (det > eps) return 1;
            if (det < -eps) return -1;
        }
        return orientation(a_, b_, c_, d);
    }

private:
    Vec3 a_, b_, c_, n_, m_;
};

}  // namespace geomesh

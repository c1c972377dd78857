#pragma once
/// \file predicates.h
/// Exact geometric predicates on double coordinates (CGAL's exact-predicates kernel behind a
/// plain interface, so that CGAL headers stay out of widely included files).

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

}  // namespace geomesh

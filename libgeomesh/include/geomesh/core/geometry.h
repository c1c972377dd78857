#pragma once
/// \file geometry.h
/// Floating-point closest-point queries (distances, projections) and small face helpers.
/// Decisions about where things are (orientation, intersection) belong to the exact predicates
/// in predicates.h.

#include <array>
#include <cstdio>
#include <string>

#include "geomesh/core/mesh.h"

namespace geomesh {

/// The closest point of triangle (a, b, c) to p and the feature it lies on: 0-2 the vertex a, b,
/// c; 3 the edge ab, 4 bc, 5 ca; 6 the interior (Ericson, Real-Time Collision Detection 5.1.5).
struct ClosestPoint {
    Vec3 point;
    int feature;
};

inline ClosestPoint closest_on_triangle(const Vec3& p,
                                        const Vec3& a,
                                        const Vec3& b,
                                        const Vec3& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = OpenMesh::dot(ab, ap), d2 = OpenMesh::dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) return {a, 0};
    const Vec3 bp = p - b;
    const double d3 = OpenMesh::dot(ab, bp), d4 = OpenMesh::dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) return {b, 1};
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return {a + (d1 / (d1 - d3)) * ab, 3};
    const Vec3 cp = p - c;
    const double d5 = OpenMesh::dot(ab, cp), d6 = OpenMesh::dot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) return {c, 2};
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return {a + (d2 / (d2 - d6)) * ac, 5};
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), 4};
    }
    const double denom = va + vb + vc;
    if (denom == 0.0) return {a, 0};
    return {a + (vb / denom) * ab + (vc / denom) * ac, 6};
}

/// The three corners of face f, in the face's order.
inline std::array<Vec3, 3> face_corners(const TriMesh& m, FaceHandle f) {
    auto it = m.cfv_iter(f);
    const Vec3 a = m.point(*it), b = m.point(*++it), c = m.point(*++it);
    return {a, b, c};
}

/// "(x, y, z)" to the millimetre, for messages and reports.
inline std::string format_point(const Vec3& p) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", p[0], p[1], p[2]);
    return buf;
}

}  // namespace geomesh

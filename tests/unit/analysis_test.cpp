#include "geomesh/core/analysis.h"

#include <gtest/gtest.h>

#include <cmath>

#include "geomesh/core/error.h"
#include "support/shapes.h"

using namespace geomesh;

TEST(AnalysisTest, menger_curvature_of_points_on_a_circle) {
    const double r = 2.5;
    auto p = [r](double a) { return Vec3(r * std::cos(a), r * std::sin(a), 0.0); };
    EXPECT_NEAR(menger_curvature(p(0.1), p(0.5), p(1.3)), 1.0 / r, 1e-12);
    EXPECT_EQ(menger_curvature(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(3, 0, 0)), 0.0);
}

TEST(AnalysisTest, square_grid_has_one_external_loop_with_four_corners) {
    Model m = test::grid_model(4, 2.0);
    const auto loops = boundary_loops(m, 0);
    ASSERT_EQ(loops.size(), 1u);
    EXPECT_TRUE(loops[0].is_external);
    EXPECT_NEAR(loops[0].length, 8.0, 1e-12);
    EXPECT_EQ(loops[0].corners.size(), 4u);
    EXPECT_EQ(loop_segments(loops[0]).size(), 4u);
}

TEST(AnalysisTest, hole_is_internal) {
    RawModel raw;
    raw.source = "holed";
    test::add_grid(raw, "g", 4, 4.0, 0.0);
    // Remove the 2 triangles of the central cells (i,j) in {1,2}: a hole.
    auto& tris = raw.surfaces[0].triangles;
    std::vector<std::array<int, 3>> kept;
    for (std::size_t t = 0; t < tris.size(); ++t) {
        const int cell = static_cast<int>(t / 2);
        const int i = cell % 4, j = cell / 4;
        if (!((i == 1 || i == 2) && (j == 1 || j == 2))) kept.push_back(tris[t]);
    }
    tris = kept;
    Model m = assemble(raw);
    const auto loops = boundary_loops(m, 0);
    ASSERT_EQ(loops.size(), 2u);
    EXPECT_NE(loops[0].is_external, loops[1].is_external);
    for (const auto& l : loops) {
        EXPECT_NEAR(l.length, l.is_external ? 16.0 : 8.0, 1e-12);
    }
}

TEST(AnalysisTest, boundary_tangent_normal_points_out_of_the_surface) {
    Model m = test::grid_model(4, 1.0);
    const Surface& s = m.surfaces[0];
    for (auto v : s.mesh.vertices()) {
        const Vec3 p = s.mesh.point(v);
        if (p[0] == 0.0 && p[1] > 0.0 && p[1] < 1.0) {
            const Vec3 n = boundary_tangent_normal(m, 0, v);
            EXPECT_NEAR(n[0], -1.0, 1e-12);
            EXPECT_NEAR(n[2], 0.0, 1e-12);
        }
    }
}

TEST(AnalysisTest, non_manifold_edges_are_ridges_and_curve_ends_are_corners) {
    Model m = test::book_model(3);
    const FeatureReport r = detect_features(m);
    EXPECT_EQ(r.non_manifold_edges, 3u * 3u);  // counted once per surface holding it
    for (const Surface& s : m.surfaces) {
        for (auto v : s.mesh.vertices()) {
            const Vec3 p = s.mesh.point(v);
            if (p[0] == 0.0 && p[2] == 0.0 && (p[1] == 0.0 || p[1] == 1.0)) {
                EXPECT_TRUE(s.mesh.property(s.prop.vertex_flags, v) & kVertexCorner);
            }
        }
    }
    // A spine node in the middle has one normal per sector (one sector per page here).
    for (auto v : m.surfaces[0].mesh.vertices()) {
        const Vec3 p = m.surfaces[0].mesh.point(v);
        if (p[0] == 0.0 && p[2] == 0.0 && p[1] > 0.0 && p[1] < 1.0) {
            EXPECT_EQ(multi_normals(m, 0, v).size(), 1u);
        }
    }
}

TEST(AnalysisTest, dihedral_ridge_detected_on_a_folded_sheet) {
    RawModel raw;
    raw.source = "fold";
    raw.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 0, 1}, {2, 1, 1}};
    RawSurface s;
    s.name = "fold";
    s.triangles = {{0, 1, 3}, {0, 3, 2}, {1, 4, 5}, {1, 5, 3}};
    raw.surfaces.push_back(s);
    Model m = assemble(raw);
    FeatureParams p;
    p.ridge_angle_deg = 30.0;
    EXPECT_EQ(detect_features(m, p).ridge_edges, 1u);  // the fold x = 1 (45 degrees)
    p.ridge_angle_deg = 50.0;
    EXPECT_EQ(detect_features(m, p).ridge_edges, 0u);
    FeatureParams bad;
    bad.ridge_angle_deg = -1.0;
    EXPECT_THROW(validate(bad), InvalidInput);
}

TEST(AnalysisTest, orient_triangles_keeps_the_majority) {
    std::vector<std::array<int, 3>> t = {{0, 1, 2}, {2, 1, 3}, {3, 1, 4}, {4, 1, 5}};
    t[1] = {1, 2, 3};  // flip the second
    const OrientationResult r = orient_triangles(t);
    EXPECT_EQ(r.components, 1u);
    EXPECT_EQ(r.flipped, 1u);
    EXPECT_EQ(r.non_orientable, 0u);
}

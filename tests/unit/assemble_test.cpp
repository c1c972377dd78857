#include "geomesh/core/assemble.h"

#include <gtest/gtest.h>

#include "geomesh/core/error.h"
#include "geomesh/quality.h"
#include "support/shapes.h"

using namespace geomesh;

TEST(AssembleTest, welds_parts_that_repeat_border_vertices) {
    // Two patches of one surface, each with its own copy of the shared border (GOCAD TFACE).
    RawModel raw;
    raw.source = "parts";
    raw.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    raw.patches = {RawPatch{1, "a"}, RawPatch{2, "b"}};
    RawSurface s;
    s.name = "s";
    s.triangles = {{0, 1, 2}, {3, 5, 4}};
    s.triangle_patch = {0, 1};
    raw.surfaces.push_back(s);
    AssembleReport rep;
    Model m = assemble(raw, {}, &rep);
    EXPECT_EQ(rep.welded_vertices, 2u);
    EXPECT_EQ(rep.duplicate_nodes, 0u);
    EXPECT_TRUE(rep.warnings.empty());
    ASSERT_EQ(m.surfaces.size(), 1u);
    EXPECT_EQ(m.surfaces[0].mesh.n_vertices(), 4u);
    EXPECT_EQ(model_edge_counts(m).open, 4u);  // one connected square, not two cracked triangles
    test::expect_valid(m);
}

TEST(AssembleTest, links_coincident_vertices_of_different_surfaces) {
    Model m = test::book_model(3);
    EXPECT_EQ(m.surfaces.size(), 3u);
    EXPECT_EQ(m.links.non_manifold_edges(m).size(), 3u);
    const auto curves = m.links.curves(m);
    ASSERT_EQ(curves.size(), 1u);
    EXPECT_EQ(curves[0].nodes.size(), 4u);
    EXPECT_EQ(curves[0].surfaces.size(), 3u);
    test::expect_valid(m);
}

TEST(AssembleTest, removes_degenerate_and_duplicate_triangles_with_warnings) {
    RawModel raw;
    raw.source = "bad.obj";
    raw.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    RawSurface s;
    s.name = "s";
    s.triangles = {{0, 1, 2}, {1, 3, 2}, {0, 0, 1}, {2, 1, 0}};
    s.triangle_line = {3, 4, 5, 6};
    raw.surfaces.push_back(s);
    AssembleReport rep;
    Model m = assemble(raw, {}, &rep);
    EXPECT_EQ(rep.degenerate_triangles, 1u);
    EXPECT_EQ(rep.duplicate_triangles, 1u);
    EXPECT_EQ(m.face_count(), 2u);
    ASSERT_EQ(rep.warnings.size(), 2u);
    EXPECT_NE(rep.warnings[0].find("bad.obj:5"), std::string::npos) << rep.warnings[0];
    AssembleOptions strict;
    strict.strict = true;
    EXPECT_THROW(assemble(raw, strict), InvalidInput);
}

TEST(AssembleTest, reorients_a_flipped_triangle) {
    RawModel raw;
    raw.source = "flip";
    raw.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 0, 0}};
    RawSurface s;
    s.name = "s";
    s.triangles = {{0, 1, 2}, {1, 3, 2}, {1, 3, 4}};  // the last runs 1->3 like its neighbour
    raw.surfaces.push_back(s);
    AssembleReport rep;
    Model m = assemble(raw, {}, &rep);
    EXPECT_EQ(rep.reoriented_triangles, 1u);
    EXPECT_EQ(m.face_count(), 3u);
    // All normals agree.
    const Surface& surf = m.surfaces[0];
    for (auto f : surf.mesh.faces()) {
        EXPECT_GT(surf.mesh.calc_face_normal(f)[2], 0.0);
    }
}

TEST(AssembleTest, refuses_out_of_range_and_non_finite_input) {
    RawModel raw;
    raw.source = "x";
    raw.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    RawSurface s;
    s.name = "s";
    s.triangles = {{0, 1, 7}};
    raw.surfaces.push_back(s);
    EXPECT_THROW(assemble(raw), InvalidInput);
    raw.surfaces[0].triangles = {{0, 1, 2}};
    raw.points[1][0] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(assemble(raw), InvalidInput);
}

TEST(AssembleTest, non_manifold_edge_within_one_surface_stays_linked) {
    RawModel raw;
    raw.source = "fan3";
    raw.points = {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 0, 1}};
    RawSurface s;
    s.name = "s";
    s.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
    raw.surfaces.push_back(s);
    AssembleReport rep;
    Model m = assemble(raw, {}, &rep);
    EXPECT_EQ(m.face_count(), 3u);
    EXPECT_GE(rep.split_vertices, 1u);
    EXPECT_EQ(model_edge_counts(m).non_manifold, 1u);
    test::expect_valid(m);
}

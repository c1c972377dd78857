#include "geomesh/core/model.h"

#include <gtest/gtest.h>

#include "support/shapes.h"

using namespace geomesh;

TEST(ModelTest, surface_kind_names_round_trip) {
    for (SurfaceKind k : {SurfaceKind::unknown, SurfaceKind::horizon, SurfaceKind::fault,
                          SurfaceKind::boundary, SurfaceKind::extracted}) {
        EXPECT_EQ(surface_kind_from_string(to_string(k)), k);
    }
    EXPECT_EQ(surface_kind_from_string("normal_fault"), SurfaceKind::fault);
    EXPECT_EQ(surface_kind_from_string("top"), SurfaceKind::horizon);
}

TEST(ModelTest, coordinates_are_double_precision) {
    Model m;
    Surface& s = m.add_surface("utm", SurfaceKind::fault);
    const Vec3 p(276886.0625123, 3810210.1251234, -2184.75634765625);
    VertexHandle v = s.add_vertex(p, 0);
    EXPECT_EQ(s.mesh.point(v), p);  // float traits would quantise this
}

TEST(ModelTest, copy_keeps_properties_usable) {
    Model m = test::grid_model(3);
    Model copy = m;
    Surface& s = copy.surfaces[0];
    for (auto f : s.mesh.faces()) {
        EXPECT_EQ(s.mesh.property(s.prop.surface_id, f), s.id);
    }
    test::expect_valid(copy);
}

TEST(ModelTest, node_numbering_counts_linked_nodes_once) {
    Model m = test::book_model(4);
    const NodeNumbering n = number_nodes(m);
    // 3 pages of 25 vertices share the 5 nodes of the spine.
    EXPECT_EQ(m.vertex_count(), 75u);
    EXPECT_EQ(n.points.size(), 75u - 2u * 5u);
}

TEST(ModelTest, face_regions_follow_region_sides) {
    Model m = test::grid_model(2);
    const int patch = m.patches.front().id;
    m.regions.push_back(Region{0, "above", {RegionSide{patch, true}}, false, "above"});
    m.regions.push_back(Region{1, "below", {RegionSide{patch, false}}, false, "below"});
    m.assign_face_regions();
    const Surface& s = m.surfaces[0];
    for (auto f : s.mesh.faces()) {
        EXPECT_EQ(s.mesh.property(s.prop.region, f)[0], 0);
        EXPECT_EQ(s.mesh.property(s.prop.region, f)[1], 1);
    }
}

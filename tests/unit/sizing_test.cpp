#include "geomesh/sizing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "geomesh/core/analysis.h"
#include "geomesh/core/error.h"
#include "support/shapes.h"

using namespace geomesh;

TEST(SizingTest, point_and_line_sources_grow_flite_style) {
    Source s;
    s.a = Vec3(0.0);
    s.spacing = 10.0;
    s.inner_radius = 100.0;
    s.outer_radius = 200.0;
    EXPECT_DOUBLE_EQ(s.at(Vec3(50, 0, 0)), 10.0);
    EXPECT_NEAR(s.at(Vec3(200, 0, 0)), 20.0, 1e-12);  // doubles over outer - inner
    EXPECT_NEAR(s.at(Vec3(300, 0, 0)), 40.0, 1e-12);
    s.type = Source::Type::line;
    s.b = Vec3(1000, 0, 0);
    EXPECT_DOUBLE_EQ(s.at(Vec3(500, 50, 0)), 10.0);
    EXPECT_NEAR(s.at(Vec3(500, 200, 0)), 20.0, 1e-12);
}

TEST(SizingTest, curvature_spacing_is_the_chord_of_the_tolerance) {
    Model m = test::grid_model(2);
    SizingParams p;
    p.spacing = 100.0;
    p.curvature_tolerance = 1.0;
    p.min_spacing = 5.0;
    p.max_spacing = 100.0;
    SizingField f(p, m);
    // Radius 200, sagitta 1: chord 2 sqrt(1 * 399).
    EXPECT_NEAR(f.from_curvature(1.0 / 200.0), 2.0 * std::sqrt(399.0), 1e-9);
    EXPECT_DOUBLE_EQ(f.from_curvature(0.0), 100.0);
    EXPECT_DOUBLE_EQ(f.from_curvature(10.0), 5.0);  // clamped
    EXPECT_DOUBLE_EQ(f.at(0, Vec3(0.0), 1.0 / 200.0), 2.0 * std::sqrt(399.0));
}

TEST(SizingTest, quadric_curvature_of_a_sphere) {
    // An icosphere-like cap: points on a sphere of radius 50, triangulated as a grid in (u, v).
    RawModel raw;
    raw.source = "sphere";
    const int n = 24;
    const double r = 50.0;
    for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
            const double u = -0.6 + 1.2 * i / n, v = -0.6 + 1.2 * j / n;
            raw.points.emplace_back(r * std::sin(u) * std::cos(v), r * std::sin(v),
                                    r * std::cos(u) * std::cos(v));
        }
    }
    RawSurface s;
    s.name = "cap";
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            const int a = j * (n + 1) + i;
            s.triangles.push_back({a, a + 1, a + n + 2});
            s.triangles.push_back({a, a + n + 2, a + n + 1});
        }
    }
    raw.surfaces.push_back(s);
    Model m = assemble(raw);
    detect_features(m);
    compute_curvature(m, 0);
    const Surface& surf = m.surfaces[0];
    int checked = 0;
    for (auto v : surf.mesh.vertices()) {
        if (surf.mesh.is_boundary(v)) continue;
        EXPECT_NEAR(surf.mesh.property(surf.prop.curvature, v), 1.0 / r, 0.1 / r);
        ++checked;
    }
    EXPECT_GT(checked, 400);
}

TEST(SizingTest, gradation_limits_the_growth_between_neighbours) {
    Model m = test::grid_model(20, 1000.0);  // 50 m edges
    SizingParams p;
    p.spacing = 400.0;
    p.sources.push_back(Source{Source::Type::point, Vec3(500, 500, 0), Vec3(0.0), 10.0, 0.0, 1.0});
    SizingField f(p, m);
    const double ratio = assign_spacing(m, f, 0.15, 50);
    const Surface& s = m.surfaces[0];
    for (auto e : s.mesh.edges()) {
        auto h = s.mesh.halfedge_handle(e, 0);
        const double a = s.mesh.property(s.prop.spacing, s.mesh.from_vertex_handle(h));
        const double b = s.mesh.property(s.prop.spacing, s.mesh.to_vertex_handle(h));
        EXPECT_LE(std::abs(a - b), 0.15 * s.mesh.calc_edge_length(e) + 1e-9);
    }
    EXPECT_GT(ratio, 1.0);
    EXPECT_LE(ratio, 1.0 + 0.15 * std::sqrt(2.0) * 50.0 / 10.0 + 1e-9);  // diagonal edges
}

TEST(SizingTest, background_vtu_is_interpolated_linearly) {
    const auto path = std::filesystem::temp_directory_path() / "geomesh_background.vtu";
    {
        std::ofstream out(path);
        out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid>"
               "<Piece NumberOfPoints=\"4\" NumberOfCells=\"1\"><Points><DataArray "
               "type=\"Float64\" "
               "NumberOfComponents=\"3\" format=\"ascii\">0 0 0 10 0 0 0 10 0 0 0 "
               "10</DataArray></Points>"
               "<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2 "
               "3</DataArray>"
               "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">4</DataArray>"
               "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">10</DataArray></Cells>"
               "<PointData><DataArray type=\"Float64\" Name=\"spacing\" format=\"ascii\">1 3 5 "
               "7</DataArray>"
               "</PointData></Piece></UnstructuredGrid></VTKFile>\n";
    }
    Model m = test::grid_model(2);
    SizingParams p;
    p.background = path.string();
    SizingField f(p, m);
    EXPECT_NEAR(f.at(0, Vec3(5, 0, 0), 0.0), 2.0, 1e-12);
    EXPECT_NEAR(f.at(0, Vec3(2, 2, 2), 0.0), 1.0 + 0.2 * 2 + 0.2 * 4 + 0.2 * 6, 1e-12);
    p.background = (std::filesystem::temp_directory_path() / "no_such.vtu").string();
    EXPECT_THROW(SizingField(p, m), IoError);
}

TEST(SizingTest, parameters_validate_and_round_trip_json) {
    SizingParams p;
    EXPECT_THROW(validate(p), InvalidInput);  // no sizing at all
    p.spacing = -1.0;
    EXPECT_THROW(validate(p), InvalidInput);
    p.spacing = 10.0;
    p.min_spacing = 5.0;
    p.max_spacing = 2.0;
    EXPECT_THROW(validate(p), InvalidInput);
    p.max_spacing = 20.0;
    p.surface_spacing["fault"] = 3.0;
    p.sources.push_back(Source{Source::Type::line, Vec3(1, 2, 3), Vec3(4, 5, 6), 2.0, 1.0, 3.0});
    EXPECT_NO_THROW(validate(p));
    SizingParams q;
    sizing_from_json(q, nlohmann::json::parse(to_json(p).dump()));
    EXPECT_EQ(to_json(q).dump(), to_json(p).dump());
    EXPECT_THROW(sizing_from_json(q, nlohmann::json::parse(R"({"spacnig": 3})")), InvalidInput);
    EXPECT_THROW(sizing_from_json(q, nlohmann::json::parse(R"({"spacing": "x"})")), InvalidInput);
    SizingParams d;
    d.spacing = 1.0;
    EXPECT_NO_THROW(validate(d));  // defaults validate
}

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

namespace {

// Square plates 1 km across at the given heights (10 x 10 grids), and a plate through the line
// x = z = 0 rising at 45 deg, which crosses them all.
Model plates(const std::vector<std::pair<std::string, double>>& heights, bool steep) {
    RawModel raw;
    raw.source = "plates";
    for (const auto& [name, z] : heights) test::add_grid(raw, name, 10, 1000.0, z);
    if (steep) {
        test::add_grid(raw, "steep", 10, 1000.0, 0.0);
        const std::size_t per = 11 * 11;
        for (std::size_t k = raw.points.size() - per; k < raw.points.size(); ++k) {
            raw.points[k][2] = raw.points[k][0] - 200.0;
        }
    }
    return assemble(std::move(raw));
}

}  // namespace

// The thickness control: the spacing on each of two plates 50 m apart is 50 m (1 x the
// distance to the other), everywhere on them, also where a plate crossing at 45 deg comes
// nearer (it does not face them); a plate 350 m from the others keeps the uniform 200 m, and
// so does the steep plate.
TEST(SizingTest, thickness_is_the_distance_to_the_nearest_facing_surface) {
    Model m = plates({{"low", 0.0}, {"high", 50.0}, {"far", 400.0}}, true);
    SizingParams p;
    p.spacing = 200.0;
    p.thickness = 1.0;
    SizingField f(p, m);
    for (const Vec3& q : {Vec3(500, 500, 0), Vec3(205, 500, 0), Vec3(0, 0, 0), Vec3(1000, 1000, 0),
                          Vec3(333, 777, 0)}) {
        EXPECT_NEAR(f.at(0, q, 0.0), 50.0, 1e-9) << q;
        EXPECT_NEAR(f.at(1, q + Vec3(0, 0, 50), 0.0), 50.0, 1e-9) << q;
        EXPECT_DOUBLE_EQ(f.at(2, q + Vec3(0, 0, 400), 0.0), 200.0) << q;
    }
    EXPECT_DOUBLE_EQ(f.at(3, Vec3(500, 500, 300), 0.0), 200.0);
    const SizingField::ThicknessSummary sum = f.thickness_summary();
    EXPECT_GT(sum.samples, 0u);
    EXPECT_GT(sum.limited, 0u);
    EXPECT_LT(sum.limited, sum.samples);  // not on "far", nor on "steep"
    EXPECT_NEAR(sum.min_spacing, 50.0, 1e-9);
    EXPECT_TRUE((sum.surface == "low" && sum.facing == "high") ||
                (sum.surface == "high" && sum.facing == "low"))
        << sum.surface << " / " << sum.facing;
    // Twice the thickness: 100 m. Off: the uniform spacing, and nothing measured.
    p.thickness = 2.0;
    EXPECT_NEAR(SizingField(p, m).at(0, Vec3(500, 500, 0), 0.0), 100.0, 1e-9);
    p.thickness = 0.0;
    const SizingField off(p, m);
    EXPECT_DOUBLE_EQ(off.at(0, Vec3(500, 500, 0), 0.0), 200.0);
    EXPECT_EQ(off.thickness_summary().samples, 0u);
}

// One surface in two blocks (a horizon on both sides of a fault, 30 m apart and 20 m offset:
// across, 56 deg off the normal), one surface folded back over itself 50 m above (a U on its
// side) and two coplanar surfaces side by side: 36 m at the blocks' borders, 50 m on the fold
// away from its bend, the uniform 200 m at the bend (the other limb is reached from there
// within twice its distance), on the fold's wall (which faces nothing: its own neighbourhood is
// along it, not across) and beside the shared border.
TEST(SizingTest, thickness_is_across_blocks_and_folds_not_beside) {
    RawModel raw;
    raw.source = "parts";
    test::add_grid(raw, "blocks", 10, 1000.0, 0.0);
    test::add_grid(raw, "other", 10, 1000.0, 20.0);
    for (std::size_t k = 121; k < 242; ++k) raw.points[k][0] += 1030.0;  // 30 m beside it
    RawSurface& a = raw.surfaces[0];
    for (const auto& t : raw.surfaces[1].triangles) a.triangles.push_back(t);
    raw.surfaces.pop_back();
    // The U: columns at u along bottom (z = 0), wall (x = 1000) and top (z = 50), back over it.
    std::vector<double> us;
    for (int i = 0; i <= 10; ++i) us.push_back(100.0 * i);
    us.push_back(1025.0);
    for (int i = 0; i <= 10; ++i) us.push_back(1050.0 + 100.0 * i);
    const int base = static_cast<int>(raw.points.size());
    for (int j = 0; j <= 10; ++j) {
        for (double u : us) {
            const double y = 100.0 * j;
            raw.points.push_back(u <= 1000.0   ? Vec3(u, y, 5000.0)
                                 : u <= 1050.0 ? Vec3(1000.0, y, 5000.0 + u - 1000.0)
                                               : Vec3(2050.0 - u, y, 5050.0));
        }
    }
    RawSurface fold;
    fold.name = "fold";
    const int w = static_cast<int>(us.size());
    for (int j = 0; j < 10; ++j) {
        for (int i = 0; i + 1 < w; ++i) {
            const int q = base + j * w + i;
            fold.triangles.push_back({q, q + 1, q + w + 1});
            fold.triangles.push_back({q, q + w + 1, q + w});
        }
    }
    raw.surfaces.push_back(fold);
    // Two coplanar surfaces side by side, sharing a border: beside each other, not across.
    test::add_grid(raw, "west", 10, 1000.0, 9000.0);
    test::add_grid(raw, "east", 10, 1000.0, 9000.0);
    for (std::size_t k = raw.points.size() - 121; k < raw.points.size(); ++k) {
        raw.points[k][0] += 1000.0;
    }
    Model m = assemble(std::move(raw));
    ASSERT_EQ(m.surfaces.size(), 4u);
    SizingParams p;
    p.spacing = 200.0;
    p.thickness = 1.0;
    SizingField f(p, m);
    // The blocks' facing borders are sqrt(30^2 + 20^2) apart, off the normal: another part.
    EXPECT_NEAR(f.at(0, Vec3(1000, 500, 0), 0.0), std::sqrt(1300.0), 1e-9);
    EXPECT_NEAR(f.at(0, Vec3(1030, 500, 20), 0.0), std::sqrt(1300.0), 1e-9);
    EXPECT_DOUBLE_EQ(f.at(0, Vec3(500, 500, 0), 0.0), 200.0);
    EXPECT_NEAR(f.at(1, Vec3(500, 500, 5000), 0.0), 50.0, 1e-9);
    EXPECT_NEAR(f.at(1, Vec3(700, 300, 5050), 0.0), 50.0, 1e-9);
    // Near the bend (within twice the distance), the other limb is the bend's own inside.
    EXPECT_DOUBLE_EQ(f.at(1, Vec3(1000, 300, 5050), 0.0), 200.0);
    EXPECT_DOUBLE_EQ(f.at(1, Vec3(1000, 500, 5025), 0.0), 200.0);
    EXPECT_DOUBLE_EQ(f.at(2, Vec3(990, 500, 9000), 0.0), 200.0);
    EXPECT_DOUBLE_EQ(f.at(3, Vec3(1000, 500, 9000), 0.0), 200.0);
}

// A plate with a node pulled over its neighbour, 1 m up: the triangles around it fold over the
// next ones. They lie across from those, 1 m away, but are the plate's own neighbourhood: no
// thin layer there.
TEST(SizingTest, thickness_ignores_a_fold_over_of_the_surface_itself) {
    RawModel raw;
    raw.source = "fold-over";
    test::add_grid(raw, "plate", 10, 1000.0, 0.0);
    raw.points[5 * 11 + 5] = Vec3(650.0, 500.0, 1.0);  // (500, 500) over (600, 500)
    Model m = assemble(std::move(raw));
    SizingParams p;
    p.spacing = 200.0;
    p.thickness = 1.0;
    SizingField f(p, m);
    EXPECT_DOUBLE_EQ(f.at(0, Vec3(620, 510, 0), 0.0), 200.0);
    EXPECT_DOUBLE_EQ(f.at(0, Vec3(610, 480, 0), 0.0), 200.0);
    EXPECT_EQ(f.thickness_summary().limited, 0u);
}

// A layer thinner than the floor: min_spacing, else an eighth of the spacing.
TEST(SizingTest, thickness_spacing_stops_at_the_floor) {
    Model m = plates({{"low", 0.0}, {"high", 5.0}}, false);
    SizingParams p;
    p.spacing = 200.0;
    p.thickness = 1.0;
    EXPECT_NEAR(SizingField(p, m).at(0, Vec3(500, 500, 0), 0.0), 25.0, 1e-9);
    p.min_spacing = 10.0;
    EXPECT_NEAR(SizingField(p, m).at(0, Vec3(500, 500, 0), 0.0), 10.0, 1e-9);
    p.min_spacing = 1.0;
    EXPECT_NEAR(SizingField(p, m).at(1, Vec3(500, 500, 5), 0.0), 5.0, 1e-9);
    p.thickness = -1.0;
    EXPECT_THROW(SizingField(p, m), InvalidInput);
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
    p.thickness = 1.5;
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

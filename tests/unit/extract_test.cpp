#include "geomesh/extract.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "geomesh/core/error.h"
#include "geomesh/quality.h"
#include "support/data.h"
#include "support/shapes.h"

using namespace geomesh;

namespace {

namespace fs = std::filesystem;

// A float32 cube of labels (u fastest) with its sidecar in a scratch folder; spacing 10 x 20 x 5.
CubeHeader label_cube(const std::string& stem,
                      int nx,
                      int ny,
                      int nz,
                      const std::function<float(int, int, int)>& label) {
    const fs::path dir =
        fs::temp_directory_path() / ("geomesh_extract_test_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream out(dir / (stem + ".raw"), std::ios::binary);
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const float v = label(i, j, k);
                out.write(reinterpret_cast<const char*>(&v), 4);
            }
    out.close();
    std::ofstream(dir / (stem + ".json"))
        << R"({"dims": [)" << nx << "," << ny << "," << nz
        << R"(], "origin": [1000, 2000, -300], "spacing": [10, 20, 5], "dtype": "float32",
             "properties": {"id": ")"
        << stem << R"(.raw"}})";
    return read_cube_header((dir / (stem + ".json")).string());
}

const CleanupRule& rule_of(const ExtractReport& r, const std::string& name) {
    for (const CleanupRule& c : r.cleanup) {
        if (c.rule == name) return c;
    }
    static const CleanupRule none;
    ADD_FAILURE() << "no cleanup rule " << name;
    return none;
}

// Parameters that keep every cell as classified (no cleanup rule on).
ExtractParams raw_labels() {
    ExtractParams p;
    p.labels = true;
    p.min_cells = 0;
    p.remove_warts = false;
    p.separate = Separation::none;
    return p;
}

// Volume each region's patch sides enclose (divergence theorem over the faces).
std::map<int, double> enclosed_volumes(const Model& m) {
    std::map<int, double> patch_volume;
    for (const Surface& s : m.surfaces) {
        for (auto f : s.mesh.faces()) {
            auto it = s.mesh.cfv_iter(f);
            const Vec3 a = s.mesh.point(*it), b = s.mesh.point(*++it), c = s.mesh.point(*++it);
            patch_volume[s.mesh.property(s.prop.patch, f)] +=
                OpenMesh::dot(a - Vec3(1000, 2000, 0), OpenMesh::cross(b - a, c - a)) / 6.0;
        }
    }
    std::map<int, double> out;
    for (const Region& r : m.regions) {
        if (r.is_universe) continue;
        for (const RegionSide& side : r.sides) {
            // A region on the side the normals point to sees them inward.
            out[r.id] += (side.front ? -1.0 : 1.0) * patch_volume[side.patch];
        }
    }
    return out;
}

}  // namespace

TEST(ExtractTest, layers_with_edge_and_corner_contacts_make_a_valid_conforming_model) {
    // Two layers; two cells of label 3 that touch along an edge only, and two of label 4 that
    // touch at a corner only, inside the lower layer.
    auto label = [](int i, int j, int k) -> float {
        if ((i == 2 && j == 2 && k == 1) || (i == 3 && j == 3 && k == 1)) return 3.0f;
        if ((i == 5 && j == 1 && k == 1) || (i == 6 && j == 2 && k == 2)) return 4.0f;
        return k < 3 ? 1.0f : 2.0f;
    };
    const CubeHeader cube = label_cube("contacts", 8, 5, 6, label);
    ExtractParams p = raw_labels();
    p.label_names = {{1, "lower"}, {2, "upper"}};
    Model m;
    const ExtractReport r = extract_staircase(cube, p, m);
    test::expect_valid(m);
    ASSERT_EQ(r.regions.size(), 4u);
    EXPECT_EQ(r.regions[0].name, "lower");
    EXPECT_EQ(r.regions[2].name, "label_3");
    // Cells by an independent count.
    std::map<int, std::uint64_t> cells;
    for (int k = 0; k < 6; ++k)
        for (int j = 0; j < 5; ++j)
            for (int i = 0; i < 8; ++i) ++cells[static_cast<int>(label(i, j, k))];
    for (const ExtractRegion& g : r.regions) {
        EXPECT_EQ(g.cells, cells[static_cast<int>(g.label)]) << g.name;
        EXPECT_DOUBLE_EQ(g.volume, static_cast<double>(g.cells) * 1000.0);
    }
    EXPECT_EQ(r.outside_cells, 0u);
    // No open edge, no crossing; the two contacts each need split nodes.
    const QualityReport q = measure_quality(m);
    EXPECT_EQ(q.overall.edges.open, 0u);
    EXPECT_EQ(q.self_intersecting_pairs, 0u);
    EXPECT_EQ(q.overall.degenerate, 0u);
    EXPECT_GE(r.split_nodes, 3u);  // the edge's two ends and the corner
    EXPECT_GT(q.overall.edges.non_manifold, 0u);
    // Every region encloses exactly its cells, with the universe (the cube's outside) around.
    for (const auto& [id, v] : enclosed_volumes(m)) {
        EXPECT_NEAR(v,
                    static_cast<double>(r.regions[static_cast<std::size_t>(id - 1)].cells) * 1000.0,
                    1e-6)
            << "region " << id;
    }
    // One surface per pair of regions that touch: lower|upper, lower|3, lower|4, upper|4 (the
    // cell of 4 at k = 2 touches the upper layer), and the boundary of lower and upper (3 and 4
    // are inside).
    EXPECT_EQ(r.surfaces, 6u);
    EXPECT_EQ(r.isolated_faces, 0u);
    EXPECT_EQ(m.regions.size(), 5u);
    EXPECT_TRUE(m.regions[0].is_universe);
}

TEST(ExtractTest, ranges_pick_strata_and_leave_the_rest_outside) {
    // Values rising with depth index k: 0..9; strata [2, 5) and [5, 8) (nested in the config
    // tree), the rest outside.
    const CubeHeader cube =
        label_cube("ranges", 4, 3, 10, [](int, int, int k) { return static_cast<float>(k); });
    ExtractParams p;
    p.strata = strata_from_json(nlohmann::json::parse(
        R"([{"range": [2, 8], "split": [{"range": [2, 5], "name": "top"}, {"range": [5, 8]}]}])"));
    ASSERT_EQ(p.strata.size(), 2u);
    Model m;
    const ExtractReport r = extract_staircase(cube, p, m);
    test::expect_valid(m);
    EXPECT_EQ(r.regions[0].name, "top");
    EXPECT_EQ(r.regions[1].name, "stratum_2");
    EXPECT_EQ(r.regions[0].cells, 36u);
    EXPECT_EQ(r.regions[1].cells, 36u);
    EXPECT_EQ(r.outside_cells, 48u);
    EXPECT_EQ(measure_quality(m).overall.edges.open, 0u);
    for (const auto& [id, v] : enclosed_volumes(m)) EXPECT_NEAR(v, 36000.0, 1e-6);
}

TEST(ExtractTest, bad_selections_are_refused) {
    const CubeHeader cube =
        label_cube("bad", 3, 3, 3, [](int i, int, int) { return i == 1 ? 2.5f : 1.0f; });
    ExtractParams p;
    Model m;
    EXPECT_THROW(extract_staircase(cube, p, m), InvalidInput);  // nothing to select
    EXPECT_THROW(strata_from_bounds({1.0, 3.0, 2.0}), InvalidInput);
    EXPECT_THROW(strata_from_bounds({1.0}), InvalidInput);
    p.labels = true;
    try {
        extract_staircase(cube, p, m);
        ADD_FAILURE() << "a non-integer label was accepted";
    } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find("value 2.5 at cell (1, 0, 0)"), std::string::npos)
            << e.what();
    }
    p.labels = false;
    p.strata = strata_from_bounds({10.0, 20.0});
    try {
        extract_staircase(cube, p, m);
        ADD_FAILURE() << "an empty selection was accepted";
    } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find("nothing selected"), std::string::npos) << e.what();
    }
    EXPECT_THROW(strata_from_json(nlohmann::json::parse(R"([{"range": [2, 8], "colour": 1}])")),
                 InvalidInput);
    EXPECT_THROW(strata_from_json(
                     nlohmann::json::parse(R"([{"range": [2, 8], "split": [{"range": [1, 5]}]}])")),
                 InvalidInput);
}

TEST(ExtractTest, names_from_flat_and_listed_json) {
    EXPECT_EQ(label_names_from_json(nlohmann::json::parse(R"({"1": "a", "7": "b"})")),
              (std::map<long long, std::string>{{1, "a"}, {7, "b"}}));
    EXPECT_EQ(label_names_from_json(nlohmann::json::parse(
                  R"({"GFM": {"regions": [{"domain_id": 3, "name": "c", "color": "#fff"}]}})")),
              (std::map<long long, std::string>{{3, "c"}}));
    EXPECT_THROW(label_names_from_json(nlohmann::json::parse(R"({"x": "a"})")), InvalidInput);
}

TEST(ExtractTest, min_cells_gives_small_pieces_and_holes_to_their_neighbour) {
    // Two layers (1 below k = 4, 2 above); planted: three single cells of label 7 in the lower
    // layer, a two-cell hole of no data (NaN) in the upper one, and a 2 x 2 x 2 block of label 7
    // (8 cells) that stays.
    auto label = [](int i, int j, int k) -> float {
        if ((i == 1 && j == 1 && k == 1) || (i == 6 && j == 3 && k == 2) ||
            (i == 3 && j == 1 && k == 0)) {
            return 7.0f;
        }
        if (k == 6 && j == 2 && (i == 4 || i == 5)) return NAN;
        if (i >= 5 && i <= 6 && j >= 1 && j <= 2 && k >= 0 && k <= 1) return 7.0f;
        return k < 4 ? 1.0f : 2.0f;
    };
    const CubeHeader cube = label_cube("small", 8, 5, 8, label);
    ExtractParams p;
    p.labels = true;
    p.min_cells = 5;
    Model m;
    const ExtractReport r = extract_staircase(cube, p, m);
    test::expect_valid(m);
    EXPECT_EQ(rule_of(r, "min_cells").applied, 4u);  // the three single cells and the hole
    EXPECT_EQ(rule_of(r, "min_cells").cells, 5u);
    ASSERT_EQ(r.regions.size(), 3u);
    EXPECT_EQ(r.outside_cells, 0u);                // the hole went to the upper layer
    EXPECT_EQ(r.regions[2].cells, 8u);             // the block of 7 stays
    EXPECT_EQ(r.regions[0].cells, 4u * 40u - 8u);  // lower layer: its singles came back
    EXPECT_EQ(r.regions[1].cells, 4u * 40u);       // upper layer with its hole filled
    EXPECT_EQ(measure_quality(m).overall.edges.open, 0u);
    for (const auto& [id, v] : enclosed_volumes(m)) {
        EXPECT_NEAR(v,
                    static_cast<double>(r.regions[static_cast<std::size_t>(id - 1)].cells) * 1000.0,
                    1e-6);
    }
    // Off: every planted piece is a region's cells (the hole outside).
    p = raw_labels();
    const ExtractReport off = extract_staircase(cube, p, m);
    EXPECT_EQ(rule_of(off, "min_cells").applied, 0u);
    EXPECT_EQ(off.outside_cells, 2u);
    EXPECT_EQ(off.regions[2].cells, 11u);
}

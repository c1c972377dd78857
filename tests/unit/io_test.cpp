#include "geomesh/io/io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "geomesh/core/error.h"
#include "geomesh/quality.h"
#include "support/data.h"
#include "support/shapes.h"

using namespace geomesh;

namespace {

Model read_text(const std::string& text, Format f, const std::string& name = "test") {
    std::istringstream in(text);
    return read_model(in, f, name);
}

std::string write_text(const Model& m, Format f) {
    std::ostringstream out;
    write_model(m, out, f);
    return out.str();
}

// Same surfaces (names, ids, kinds, face counts), same node positions, same patches/regions.
void expect_same(const Model& a, const Model& b, bool names = true) {
    ASSERT_EQ(a.surfaces.size(), b.surfaces.size());
    for (std::size_t i = 0; i < a.surfaces.size(); ++i) {
        if (names) {
            EXPECT_EQ(a.surfaces[i].name, b.surfaces[i].name);
            EXPECT_EQ(a.surfaces[i].kind, b.surfaces[i].kind);
        }
        EXPECT_EQ(a.surfaces[i].id, b.surfaces[i].id);
        EXPECT_EQ(a.surfaces[i].mesh.n_faces(), b.surfaces[i].mesh.n_faces());
        EXPECT_EQ(a.surfaces[i].mesh.n_vertices(), b.surfaces[i].mesh.n_vertices());
    }
    // Same node positions, bit for bit (formats may order them differently).
    auto sorted_points = [](const Model& m) {
        std::vector<std::array<double, 3>> p;
        for (const Vec3& q : number_nodes(m).points) p.push_back({q[0], q[1], q[2]});
        std::sort(p.begin(), p.end());
        return p;
    };
    EXPECT_EQ(sorted_points(a), sorted_points(b));
    EXPECT_EQ(a.patches.size(), b.patches.size());
    ASSERT_EQ(a.regions.size(), b.regions.size());
    for (std::size_t i = 0; i < a.regions.size(); ++i) {
        EXPECT_EQ(a.regions[i].name, b.regions[i].name);
        auto sides = [](const Region& r) {
            std::vector<std::pair<int, bool>> v;
            for (const RegionSide& side : r.sides) v.emplace_back(side.patch, side.front);
            std::sort(v.begin(), v.end());
            return v;
        };
        EXPECT_EQ(sides(a.regions[i]), sides(b.regions[i]));
    }
    EXPECT_EQ(model_edge_counts(a).non_manifold, model_edge_counts(b).non_manifold);
}

}  // namespace

TEST(IoTest, formats_from_names_and_paths) {
    EXPECT_EQ(format_from_path("a/b.INP"), Format::inp);
    EXPECT_EQ(format_from_path("x.ts"), Format::ts);
    EXPECT_EQ(parse_format("msh"), Format::msh);
    EXPECT_THROW(format_from_path("noext"), InvalidInput);
    EXPECT_THROW(parse_format("dxf"), InvalidInput);
}

TEST(IoTest, inp_round_trip_keeps_links_ids_and_names) {
    Model m = test::book_model(3);
    m.surfaces[1].kind = SurfaceKind::fault;
    m.surfaces[2].name = "a name with spaces";
    Model back = read_text(write_text(m, Format::inp), Format::inp);
    expect_same(m, back);
    test::expect_valid(back);
    EXPECT_EQ(back.links.non_manifold_edges(back).size(), 3u);
}

TEST(IoTest, obj_round_trip_keeps_links_ids_and_names) {
    Model m = test::book_model(3);
    m.surfaces[0].kind = SurfaceKind::horizon;
    Model back = read_text(write_text(m, Format::obj), Format::obj);
    expect_same(m, back);
}

TEST(IoTest, off_stl_ply_round_trips_keep_geometry) {
    Model m = test::grid_model(3);
    for (Format f : {Format::off, Format::stl, Format::ply}) {
        Model back = read_text(write_text(m, f), f);
        EXPECT_EQ(back.face_count(), m.face_count()) << to_string(f);
        EXPECT_EQ(number_nodes(back).points.size(), number_nodes(m).points.size()) << to_string(f);
    }
    std::ostringstream bin;
    WriteOptions wo;
    wo.binary = true;
    write_model(m, bin, Format::stl, wo);
    EXPECT_EQ(bin.str().size(), 84u + 50u * m.face_count());
    Model back = read_text(bin.str(), Format::stl);
    EXPECT_EQ(back.face_count(), m.face_count());
    std::ostringstream plyb;
    write_model(m, plyb, Format::ply, wo);
    EXPECT_EQ(read_text(plyb.str(), Format::ply).face_count(), m.face_count());
}

TEST(IoTest, regions_survive_inp_and_obj) {
    Model m = test::grid_model(2);
    const int p = m.patches.front().id;
    m.regions.push_back(Region{0, "Universe", {RegionSide{p, false}}, true, ""});
    m.regions.push_back(Region{1, "Top layer", {RegionSide{p, true}}, false, ""});
    m.assign_face_regions();
    for (Format f : {Format::inp, Format::obj}) {
        Model back = read_text(write_text(m, f), f);
        expect_same(m, back);
        EXPECT_TRUE(back.regions[0].is_universe);
    }
}

TEST(IoTest, inp_reads_tetrahedra_and_abaqus_variants) {
    const std::string text =
        "*Heading\n** a comment\n*Node\n 10, 0., 0., 0.\n 11, 1., 0., 0.\n 12, 0., 1., 0.\n"
        " 13, 0., 0., 1.0D+00\n*Element, type=C3D4, elset=ROCK\n1, 10, 11, 12, 13\n"
        "*Element, type=STRI3, elset=TOP\n2, 10, 12,\n 11\n*Material, name=x\n*Density\n2650.\n";
    Model m = read_text(text, Format::inp);
    EXPECT_EQ(m.volume.tets.size(), 1u);
    ASSERT_EQ(m.surfaces.size(), 1u);
    EXPECT_EQ(m.surfaces[0].name, "TOP");
}

TEST(IoTest, writes_to_a_file_atomically_and_reads_back) {
    const auto dir = std::filesystem::temp_directory_path() / "geomesh_io_test";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "grid.inp").string();
    Model m = test::grid_model(2);
    write_model(m, path);
    EXPECT_EQ(read_model(path).face_count(), m.face_count());
    // A failed write leaves nothing behind.
    EXPECT_THROW(write_model(m, (dir / "missing_dir" / "x.inp").string()), IoError);
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos);
    }
    EXPECT_THROW(read_model((dir / "nope.inp").string()), IoError);
}

TEST(IoTest, vtu_and_msh_are_written) {
    Model m = test::book_model(2);
    const std::string vtu = write_text(m, Format::vtu);
    EXPECT_NE(vtu.find("NumberOfCells=\"24\""), std::string::npos);
    const std::string msh = write_text(m, Format::msh);
    EXPECT_EQ(msh.rfind("$MeshFormat\n4.1 0 8", 0), 0u);
    EXPECT_NE(msh.find("\"page1\""), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Real data, read in place from ../shared/data.

namespace {
std::vector<std::string> ts_files(const std::string& dir) {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(test::shared_data() / dir)) {
        if (e.path().extension() == ".ts") out.push_back(e.path().string());
    }
    std::sort(out.begin(), out.end());
    return out;
}

Model round_trip(const Model& m, Format f) {
    std::stringstream ss;
    write_model(m, ss, f);
    return read_model(ss, f, "round-trip." + std::string(to_string(f)));
}
}  // namespace

TEST(IoRealDataTest, cfm_native_loads_with_source_counts_and_links_abutting_faults) {
    GM_REQUIRE_DATA("scec-cfm7-wtra/native");
    const auto files = ts_files("scec-cfm7-wtra/native");
    ASSERT_EQ(files.size(), 77u);
    ReadReport rep;
    Model m = read_models(files, {}, &rep);
    EXPECT_EQ(m.surfaces.size(), 77u);
    EXPECT_EQ(m.vertex_count(), 44470u);  // SOURCE.md
    EXPECT_EQ(m.face_count(), 79483u);
    EXPECT_TRUE(rep.repairs.warnings.empty());
    // Faults that abut share nodes exactly: those become linked, not duplicated.
    EXPECT_GT(rep.repairs.welded_vertices, 0u);
    EXPECT_LT(number_nodes(m).points.size(), m.vertex_count());
    test::expect_valid(m);
    for (Format f : {Format::inp, Format::obj, Format::ts}) {
        SCOPED_TRACE(std::string(to_string(f)));
        Model back = round_trip(m, f);
        expect_same(m, back, f != Format::ts);
    }
}

TEST(IoRealDataTest, cfm_1000m_loads_and_reports_its_duplicate_nodes) {
    GM_REQUIRE_DATA("scec-cfm7-wtra/1000m");
    const auto files = ts_files("scec-cfm7-wtra/1000m");
    ASSERT_EQ(files.size(), 77u);
    ReadReport rep;
    Model m = read_models(files, {}, &rep);
    EXPECT_EQ(m.surfaces.size(), 77u);
    EXPECT_EQ(m.face_count(), 93469u);  // SOURCE.md: 93,469 triangles
    // SOURCE.md: 51,035 vertices; one fault repeats nodes, which are merged and named.
    EXPECT_GT(rep.repairs.duplicate_nodes, 0u);
    EXPECT_NE(rep.repairs.warnings.front().find("North_Channel_fault_east"), std::string::npos);
    test::expect_valid(m);
    Model back = round_trip(m, Format::inp);
    expect_same(m, back);
    ReadOptions strict;
    strict.assemble.strict = true;
    EXPECT_THROW(read_models(files, strict), InvalidInput);
}

struct MlCase {
    const char* file;
    std::size_t surfaces, triangles, patches, regions;
    std::size_t open_edges;  ///< model edges with one face: A4's fault F1 ends inside the volume
};

class IoModel3dTest : public ::testing::TestWithParam<MlCase> {};

TEST_P(IoModel3dTest, loads_with_source_counts_and_round_trips) {
    const MlCase c = GetParam();
    GM_REQUIRE_DATA(std::string("ringmesh-models/") + c.file);
    const std::string path = (test::shared_data() / "ringmesh-models" / c.file).string();
    ReadReport rep;
    Model m = read_model(path, {}, &rep);
    EXPECT_EQ(m.surfaces.size(), c.surfaces);
    EXPECT_EQ(m.face_count(), c.triangles);
    EXPECT_EQ(m.patches.size(), c.patches);
    EXPECT_EQ(m.regions.size(), c.regions);
    test::expect_valid(m);
    // Sealed models: every model edge has at least two faces around it, except the free tip
    // of a fault that ends inside a layer (A4: 77 edges, all on F1).
    EXPECT_EQ(model_edge_counts(m).open, c.open_edges);
    std::size_t universes = 0;
    for (const Region& r : m.regions) universes += r.is_universe;
    EXPECT_EQ(universes, 1u);
    for (Format f : {Format::inp, Format::obj, Format::ml}) {
        SCOPED_TRACE(std::string(to_string(f)));
        Model back = round_trip(m, f);
        expect_same(m, back, f != Format::ml);
        test::expect_valid(back);
    }
}

INSTANTIATE_TEST_SUITE_P(RingModels,
                         IoModel3dTest,
                         ::testing::Values(MlCase{"modelA1.ml", 9, 7932, 21, 5, 0},
                                           MlCase{"modelA2.ml", 6, 16346, 61, 13, 0},
                                           MlCase{"modelA4.ml", 11, 48903, 55, 9, 77}),
                         [](const ::testing::TestParamInfo<MlCase>& p) {
                             std::string name = p.param.file;
                             return name.substr(0, name.find('.'));
                         });

TEST(IoRealDataTest, gfm_block_shells_weld_into_closed_surfaces) {
    const std::string dir = "scec-gfm/web/gfm_data/GFM_2020_tsurfs/block_boundaries";
    GM_REQUIRE_DATA(dir);
    for (const char* name : {"r5.ts", "r20.ts", "r21.ts", "r23.ts"}) {
        SCOPED_TRACE(name);
        ReadReport rep;
        Model m = read_model((test::shared_data() / dir / name).string(), {}, &rep);
        ASSERT_EQ(m.surfaces.size(), 1u);
        const EdgeCounts e = model_edge_counts(m);
        EXPECT_EQ(e.open, 0u);
        EXPECT_EQ(e.non_manifold, 0u);
        EXPECT_GT(rep.repairs.welded_vertices, 0u);  // the patches repeat their borders
        test::expect_valid(m);
    }
}

TEST(IoRealDataTest, drogon_fault_with_trailing_tokens_loads) {
    GM_REQUIRE_DATA("equinor-drogon/surfaces/drogon/3/F5.ts");
    Model m = read_model((test::shared_data() / "equinor-drogon/surfaces/drogon/3/F5.ts").string());
    EXPECT_EQ(m.face_count(), 65u);
    EXPECT_EQ(m.vertex_count(), 44u);
    EXPECT_TRUE(m.meta.z_positive_down);
}

TEST(IoRealDataTest, small_ring_cubes_load_with_their_regions) {
    GM_REQUIRE_DATA("ringmesh-models/split_cube.ml");
    struct Case {
        const char* file;
        std::size_t regions, triangles;
    };
    for (const Case& c : {Case{"split_cube.ml", 3, 22}, Case{"non_split_cube.ml", 2, 22},
                          Case{"not_sealed_cube.ml", 1, 12}}) {
        SCOPED_TRACE(c.file);
        Model m = read_model((test::shared_data() / "ringmesh-models" / c.file).string());
        EXPECT_EQ(m.regions.size(), c.regions);
        EXPECT_EQ(m.face_count(), c.triangles);
        test::expect_valid(m);
        Model back = round_trip(m, Format::inp);
        expect_same(m, back);
    }
    // The deliberately unsealed cube: six separate sides, open along every side's border.
    Model open_cube =
        read_model((test::shared_data() / "ringmesh-models/not_sealed_cube.ml").string());
    EXPECT_GT(model_edge_counts(open_cube).open, 0u);
}

// Node and element ids far beyond their count (a 10^12 id: no dense table of that size) mixed
// with dense ones; a duplicate is found whichever table holds the first.
TEST(IoTest, inp_sparse_and_dense_ids) {
    const std::string text =
        "*NODE\n1, 0, 0, 0\n1000000000000, 1, 0, 0\n3, 0, 1, 0\n70000, 1, 1, 0\n"
        "*ELEMENT, TYPE=S3, ELSET=A\n5, 1, 1000000000000, 3\n900000000000, 1000000000000, 70000, "
        "3\n";
    const Model m = read_text(text, Format::inp);
    ASSERT_EQ(m.surfaces.size(), 1u);
    EXPECT_EQ(m.surfaces[0].mesh.n_faces(), 2u);
    EXPECT_EQ(m.surfaces[0].mesh.n_vertices(), 4u);
    try {
        read_text("*NODE\n1000000000000, 0, 0, 0\n2, 1, 0, 0\n1000000000000, 0, 1, 0\n",
                  Format::inp);
        FAIL() << "a node defined twice was accepted";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find(":4: node 1000000000000 defined twice"),
                  std::string::npos)
            << e.what();
    }
    try {
        read_text(text + "900000000000, 1, 3, 70000\n", Format::inp);
        FAIL() << "an element defined twice was accepted";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("element 900000000000 defined twice"),
                  std::string::npos)
            << e.what();
    }
}

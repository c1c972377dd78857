#include "geomesh/io/io.h"

#include <gtest/gtest.h>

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
    const NodeNumbering na = number_nodes(a), nb = number_nodes(b);
    ASSERT_EQ(na.points.size(), nb.points.size());
    for (std::size_t i = 0; i < na.points.size(); ++i) {
        ASSERT_EQ(na.points[i], nb.points[i]) << "node " << i;
    }
    EXPECT_EQ(a.patches.size(), b.patches.size());
    ASSERT_EQ(a.regions.size(), b.regions.size());
    for (std::size_t i = 0; i < a.regions.size(); ++i) {
        EXPECT_EQ(a.regions[i].name, b.regions[i].name);
        EXPECT_EQ(a.regions[i].sides, b.regions[i].sides);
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
    m.regions.push_back(Region{0, "Universe", {RegionSide{p, false}}, true});
    m.regions.push_back(Region{1, "Top layer", {RegionSide{p, true}}, false});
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

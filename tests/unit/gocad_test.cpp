// Tests of the GOCAD TSurf (.ts) and Model3d (.ml) readers and writers (io.h).

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "geomesh/core/assemble.h"
#include "geomesh/core/error.h"
#include "geomesh/io/io.h"
#include "support/data.h"

namespace geomesh {
namespace {

namespace fs = std::filesystem;

using test::shared_data;

RawModel parse_file(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw IoError("cannot open " + path.string());
    }
    return parse_gocad(in, path.string());
}

RawModel parse_text(const std::string& text, const std::string& source = "test.ts") {
    std::istringstream in(text);
    return parse_gocad(in, source);
}

std::size_t triangle_count(const RawModel& raw) {
    std::size_t n = 0;
    for (const RawSurface& s : raw.surfaces) {
        n += s.triangles.size();
    }
    return n;
}

// Runs parse_gocad on `text` and returns the IoError message ("" when nothing was thrown).
std::string parse_error(const std::string& text, const std::string& source = "bad.ts") {
    try {
        parse_text(text, source);
    } catch (const IoError& e) {
        return e.what();
    }
    return {};
}

// Signed volume of triangles (sum of dot(a, cross(b, c)) / 6).
double signed_volume(const RawModel& raw, const std::set<int>& patches) {
    double v = 0.0;
    for (const RawSurface& s : raw.surfaces) {
        for (std::size_t t = 0; t < s.triangles.size(); ++t) {
            if (!patches.count(s.triangle_patch[t])) {
                continue;
            }
            const Vec3& a = raw.points[static_cast<std::size_t>(s.triangles[t][0])];
            const Vec3& b = raw.points[static_cast<std::size_t>(s.triangles[t][1])];
            const Vec3& c = raw.points[static_cast<std::size_t>(s.triangles[t][2])];
            v += OpenMesh::dot(a, OpenMesh::cross(b, c)) / 6.0;
        }
    }
    return v;
}

const char* const kTwoTriangles = R"(GOCAD TSurf 1
HEADER {
name: sheet
}
TFACE
VRTX 1 0 0 0
VRTX 2 1 0 0
VRTX 3 0 1 0
VRTX 4 1 1 0
TRGL 1 2 3
TRGL 2 4 3
END
)";

// ---------------------------------------------------------------------------------------------
// Small inline files

TEST(GocadTest, reads_minimal_tsurf) {
    const RawModel raw = parse_text(kTwoTriangles);
    ASSERT_EQ(raw.surfaces.size(), 1u);
    EXPECT_EQ(raw.surfaces[0].name, "sheet");
    EXPECT_EQ(raw.points.size(), 4u);
    EXPECT_EQ(raw.surfaces[0].triangles.size(), 2u);
    EXPECT_EQ(raw.patches.size(), 1u);
    EXPECT_TRUE(raw.indexed_nodes);
    EXPECT_EQ(raw.surfaces[0].triangle_patch, (std::vector<int>{0, 0}));
    EXPECT_EQ(raw.surfaces[0].triangle_line, (std::vector<std::size_t>{10, 11}));
    EXPECT_EQ(raw.surfaces[0].triangles[1], (std::array<int, 3>{1, 3, 2}));
}

TEST(GocadTest, reads_pvrtx_properties) {
    const RawModel raw = parse_text(R"(GOCAD TSurf 1
HEADER {name:props}
PROPERTIES " first prop" b
NO_DATA_VALUES -99999 -99999
ESIZES 1 1
TFACE
PVRTX 10 0 0 0 1.5 -2 CNXYZ
PVRTX 20 1 0 0 2.5 -3
PVRTX 30 0 1 0 3.5 -4
TRGL 10 20 30
END
)");
    ASSERT_EQ(raw.surfaces.size(), 1u);
    EXPECT_EQ(raw.surfaces[0].name, "props");
    EXPECT_EQ(raw.surfaces[0].attribute_names, (std::vector<std::string>{"first prop", "b"}));
    ASSERT_EQ(raw.point_attributes.count("first prop"), 1u);
    EXPECT_EQ(raw.point_attributes.at("first prop"), (std::vector<double>{1.5, 2.5, 3.5}));
    EXPECT_EQ(raw.point_attributes.at("b"), (std::vector<double>{-2, -3, -4}));
}

TEST(GocadTest, names_components_of_vector_properties) {
    const RawModel raw = parse_text(R"(GOCAD TSurf 1
PROPERTIES vec s
ESIZES 3 1
TFACE
PVRTX 1 0 0 0 1 2 3 4
PVRTX 2 1 0 0 5 6 7 8
PVRTX 3 0 1 0 9 10 11 12
TRGL 1 2 3
END
)");
    EXPECT_EQ(raw.surfaces[0].attribute_names,
              (std::vector<std::string>{"vec_0", "vec_1", "vec_2", "s"}));
    EXPECT_EQ(raw.point_attributes.at("vec_1"), (std::vector<double>{2, 6, 10}));
    EXPECT_EQ(raw.point_attributes.at("s"), (std::vector<double>{4, 8, 12}));
}

TEST(GocadTest, maps_atoms_to_existing_points) {
    const RawModel raw = parse_text(R"(GOCAD TSurf 1
TFACE
VRTX 1 0 0 0
VRTX 2 1 0 0
VRTX 3 0 1 0
TRGL 1 2 3
TFACE
ATOM 4 2
ATOM 5 3
VRTX 6 1 1 0
TRGL 4 6 5
END
)");
    EXPECT_EQ(raw.points.size(), 4u);
    EXPECT_EQ(raw.patches.size(), 2u);
    ASSERT_EQ(raw.surfaces[0].triangles.size(), 2u);
    EXPECT_EQ(raw.surfaces[0].triangles[1], (std::array<int, 3>{1, 3, 2}));
    EXPECT_EQ(raw.surfaces[0].triangle_patch, (std::vector<int>{0, 1}));
}

TEST(GocadTest, vertex_ids_are_per_tsurf) {
    const RawModel raw = parse_text(R"(GOCAD TSurf 1
HEADER {
name: a
}
TFACE
VRTX 1 0 0 0
VRTX 2 1 0 0
VRTX 3 0 1 0
TRGL 1 2 3
END
GOCAD TSurf 1
HEADER {
name: a
}
GEOLOGICAL_TYPE normal_fault
GEOLOGICAL_FEATURE F1
TFACE
VRTX 1 0 0 5
VRTX 2 1 0 5
VRTX 3 0 1 5
TRGL 3 2 1
END
)");
    ASSERT_EQ(raw.surfaces.size(), 2u);
    EXPECT_EQ(raw.surfaces[0].name, "a");
    EXPECT_EQ(raw.surfaces[1].name, "a_2");
    EXPECT_EQ(raw.surfaces[1].kind, SurfaceKind::fault);
    EXPECT_EQ(raw.surfaces[1].info.at("gocad_type"), "normal_fault");
    EXPECT_EQ(raw.surfaces[1].info.at("gocad_feature"), "F1");
    EXPECT_EQ(raw.surfaces[1].triangles[0], (std::array<int, 3>{5, 4, 3}));
}

TEST(GocadTest, reads_coordinate_system) {
    const RawModel raw = parse_text(R"(GOCAD TSurf 1
GOCAD_ORIGINAL_COORDINATE_SYSTEM
NAME " Pdgm_Epic Local"
AXIS_NAME "X" "Y" "Depth"
AXIS_UNIT "ft" "ft" "ft"
ZPOSITIVE Depth
END_ORIGINAL_COORDINATE_SYSTEM
TFACE
VRTX 1 0 0 100
VRTX 2 1 0 100
VRTX 3 0 1 100
TRGL 1 2 3
END
)",
                                    "/some/dir/my_surface.ts");
    EXPECT_EQ(raw.meta.crs, "Pdgm_Epic Local");
    EXPECT_EQ(raw.meta.axis_names, (std::vector<std::string>{"X", "Y", "Depth"}));
    EXPECT_EQ(raw.meta.units, "ft");
    EXPECT_TRUE(raw.meta.z_positive_down);
    EXPECT_EQ(raw.points[0][2], 100.0);             // kept as stored, no sign flip
    EXPECT_EQ(raw.surfaces[0].name, "my_surface");  // no HEADER name: the file stem
}

TEST(GocadTest, skips_other_objects_and_tolerates_vrtx_trailing_tokens) {
    const RawModel raw = parse_text(R"(GOCAD VSet 1
HEADER {
name: points
}
VRTX 1 0 0 0
END
GOCAD PLine 1
ILINE
VRTX 1 0 0 0
VRTX 2 1 1 1
SEG 1 2
END
GOCAD TSurf 1
TFACE
VRTX 1 0 0 0 CNXYZ
VRTX 2 1 0 0 CNXYZ
VRTX 3 0 1 0 CNXYZ
TRGL 1 2 3
BSTONE 1
BORDER 4 1 2
END
)");
    ASSERT_EQ(raw.surfaces.size(), 1u);
    EXPECT_EQ(raw.points.size(), 3u);
}

const char* const kSmallModel3d = R"(GOCAD Model3d 1
HEADER {
name: tiny
}
TSURF s
TFACE 1 boundary s
  0 0 0
  1 0 0
  0 1 0
TFACE 2 boundary s
  1 0 0
  1 1 0
  0 1 0
REGION 3 Universe
  -1 -2 0
REGION 4 inside
  +1 +2 0
LAYER L
  4 0
END
GOCAD TSurf 1
HEADER {
name: s
}
TFACE
VRTX 1 0 0 0
VRTX 2 1 0 0
VRTX 3 0 1 0
TRGL 1 2 3
TFACE
VRTX 4 1 1 0
TRGL 2 4 3
END
)";

TEST(GocadTest, reads_model3d_patches_and_regions) {
    const RawModel raw = parse_text(kSmallModel3d, "tiny.ml");
    EXPECT_EQ(raw.meta.name, "tiny");
    ASSERT_EQ(raw.patches.size(), 2u);
    EXPECT_EQ(raw.patches[0].id, 1);
    EXPECT_EQ(raw.patches[1].id, 2);
    EXPECT_EQ(raw.patches[0].name, "boundary");
    ASSERT_EQ(raw.regions.size(), 2u);
    EXPECT_EQ(raw.regions[0].name, "Universe");
    EXPECT_TRUE(raw.regions[0].is_universe);
    EXPECT_FALSE(raw.regions[1].is_universe);
    EXPECT_EQ(raw.regions[0].id, 3);
    EXPECT_EQ(raw.regions[0].sides,
              (std::vector<RegionSide>{RegionSide{0, true}, RegionSide{1, true}}));
    EXPECT_EQ(raw.regions[1].sides,
              (std::vector<RegionSide>{RegionSide{0, false}, RegionSide{1, false}}));
}

// ---------------------------------------------------------------------------------------------
// Malformed input: each case is an IoError that names the file and the line.

TEST(GocadTest, rejects_empty_and_non_gocad_input) {
    EXPECT_NE(parse_error("").find("not a GOCAD file"), std::string::npos);
    EXPECT_NE(parse_error("\n\n   \n").find("not a GOCAD file"), std::string::npos);
    EXPECT_NE(parse_error("solid cube\nfacet normal 0 0 1\n").find("not a GOCAD file"),
              std::string::npos);
    EXPECT_NE(parse_error("v 0 0 0\nv 1 0 0\n").find("bad.ts:1:"), std::string::npos);
    // Binary data.
    EXPECT_NE(parse_error(std::string("GOCAD TSurf 1\nVR\0TX", 19)).find("bad.ts:2:"),
              std::string::npos);
}

struct BadCase {
    const char* what;
    std::string text;
    const char* expected;  // substring of the message, including "file:line:"
};

TEST(GocadTest, rejects_malformed_input_naming_the_line) {
    const std::string head = "GOCAD TSurf 1\nHEADER {\nname: s\n}\nTFACE\n";  // lines 1-5
    const std::string verts = "VRTX 1 0 0 0\nVRTX 2 1 0 0\nVRTX 3 0 1 0\n";   // lines 6-8
    const std::vector<BadCase> cases = {
        {"truncated (EOF before END)", head + verts + "TRGL 1 2 3\n", "bad.ts:9: unexpected end"},
        {"missing END before the next object", head + verts + "TRGL 1 2 3\nGOCAD TSurf 1\n",
         "bad.ts:10:"},
        {"unknown TRGL vertex", head + verts + "TRGL 1 2 7\nEND\n", "bad.ts:9:"},
        {"TRGL with 2 ids", head + verts + "TRGL 1 2\nEND\n", "bad.ts:9:"},
        {"TRGL with 4 ids", head + verts + "TRGL 1 2 3 1\nEND\n", "bad.ts:9:"},
        {"negative vertex id", head + "VRTX -1 0 0 0\nEND\n", "bad.ts:6:"},
        {"absurd vertex id", head + "VRTX 99999999999999999999 0 0 0\nEND\n", "bad.ts:6:"},
        {"NaN coordinate", head + "VRTX 1 nan 0 0\nEND\n", "bad.ts:6:"},
        {"infinite coordinate", head + "VRTX 1 0 inf 0\nEND\n", "bad.ts:6:"},
        {"huge coordinate", head + "VRTX 1 0 0 1e999\nEND\n", "bad.ts:6:"},
        {"VRTX with too few values", head + "VRTX 1 0 0\nEND\n", "bad.ts:6:"},
        {"PVRTX with too few property values",
         "GOCAD TSurf 1\nPROPERTIES a b\nTFACE\nPVRTX 1 0 0 0 1\nEND\n", "bad.ts:4:"},
        {"duplicate vertex id", head + verts + "VRTX 3 0 1 1\nEND\n", "bad.ts:9:"},
        {"ATOM to an unknown vertex", head + verts + "ATOM 4 9\nEND\n", "bad.ts:9:"},
        {"BSTONE to an unknown vertex", head + verts + "BSTONE 12\nEND\n", "bad.ts:9:"},
        {"BORDER to an unknown vertex", head + verts + "BORDER 5 1 12\nEND\n", "bad.ts:9:"},
        {"unterminated HEADER", "GOCAD TSurf 1\nHEADER {\nname: s\n", "bad.ts:3:"},
        {"unterminated coordinate system",
         "GOCAD TSurf 1\nGOCAD_ORIGINAL_COORDINATE_SYSTEM\nNAME x\nEND\n", "bad.ts:4:"},
        {"absurd ESIZES", "GOCAD TSurf 1\nPROPERTIES a\nESIZES 1000000000\nEND\n", "bad.ts:3:"},
        {"too many property components",
         "GOCAD TSurf 1\nPROPERTIES a b\nESIZES 1000 1000\nTFACE\nVRTX 1 0 0 0\nEND\n",
         "bad.ts:5:"},
        {"repeated property name", "GOCAD TSurf 1\nPROPERTIES a a\nEND\n", "bad.ts:2:"},
        {"ESIZES count mismatch", "GOCAD TSurf 1\nPROPERTIES a b\nESIZES 1\nEND\n", "bad.ts:3:"},
        {"truncated skipped object", "GOCAD SGrid 1\nAXIS_N 10 10 10\n", "bad.ts:2:"},
        {"text after an object", std::string(kTwoTriangles) + "garbage here\n", "bad.ts:13:"},
        {"Model3d referencing an undefined TSurf",
         "GOCAD Model3d 1\nTSURF s\nTFACE 1 none s\n 0 0 0\n 1 0 0\n 0 1 0\nEND\n" +
             std::string(kTwoTriangles),
         "bad.ts:2:"},
        {"Model3d TFACE of an undefined TSurf",
         "GOCAD Model3d 1\nTFACE 1 none nowhere\n 0 0 0\n 1 0 0\n 0 1 0\nEND\n" +
             std::string(kTwoTriangles),
         "bad.ts:2:"},
        {"Model3d REGION naming an unknown TFACE",
         "GOCAD Model3d 1\nTFACE 1 none sheet\n 0 0 0\n 1 0 0\n 0 1 0\nREGION 2 r\n +1 -7 "
         "0\nEND\n" +
             std::string(kTwoTriangles),
         "bad.ts:6:"},
        {"Model3d REGION list without 0", "GOCAD Model3d 1\nREGION 2 r\n +1 -7\n", "bad.ts:3:"},
        {"Model3d with more TFACEs than parts",
         "GOCAD Model3d 1\nTFACE 1 none sheet\nTFACE 2 none sheet\nEND\n" +
             std::string(kTwoTriangles),
         "bad.ts:3:"},
        {"Model3d missing END", "GOCAD Model3d 1\nTSURF sheet\n" + std::string(kTwoTriangles),
         "bad.ts:3:"},
        {"Model3d bad key point", "GOCAD Model3d 1\nTFACE 1 none s\n 0 0 nan\nEND\n", "bad.ts:3:"},
        {"only non-TSurf objects", "GOCAD VSet 1\nVRTX 1 0 0 0\nEND\n", "no GOCAD TSurf"},
    };
    for (const BadCase& c : cases) {
        SCOPED_TRACE(c.what);
        std::string message;
        EXPECT_THROW(
            {
                try {
                    parse_text(c.text, "bad.ts");
                } catch (const IoError& e) {
                    message = e.what();
                    throw;
                }
            },
            IoError);
        EXPECT_NE(message.find(c.expected), std::string::npos) << "message: " << message;
    }
}

TEST(GocadTest, huge_ids_allocate_nothing) {
    // Sparse ids near the int32 limit must not size any allocation.
    const RawModel raw = parse_text(R"(GOCAD TSurf 1
TFACE
VRTX 2147483647 0 0 0
VRTX 1000000000 1 0 0
VRTX 7 0 1 0
TRGL 2147483647 1000000000 7
END
)");
    EXPECT_EQ(raw.points.size(), 3u);
    EXPECT_EQ(raw.surfaces[0].triangles[0], (std::array<int, 3>{0, 1, 2}));
}

// ---------------------------------------------------------------------------------------------
// Real data (../shared/data)

TEST(GocadTest, reads_all_scec_cfm_native_and_1000m) {
    GM_REQUIRE_DATA("scec-cfm7-wtra");
    const fs::path root = shared_data() / "scec-cfm7-wtra";
    struct Expect {
        const char* dir;
        std::size_t vertices, triangles;
    };
    for (const Expect& e : {Expect{"native", 44470, 79483}, Expect{"1000m", 51035, 93469}}) {
        SCOPED_TRACE(e.dir);
        std::vector<fs::path> files;
        for (const auto& entry : fs::directory_iterator(root / e.dir)) {
            if (entry.path().extension() == ".ts") {
                files.push_back(entry.path());
            }
        }
        EXPECT_EQ(files.size(), 77u);
        std::size_t surfaces = 0, vertices = 0, triangles = 0;
        for (const fs::path& f : files) {
            const RawModel raw = parse_file(f);
            surfaces += raw.surfaces.size();
            vertices += raw.points.size();
            triangles += triangle_count(raw);
        }
        EXPECT_EQ(surfaces, 77u);
        EXPECT_EQ(vertices, e.vertices);
        EXPECT_EQ(triangles, e.triangles);
    }
}

TEST(GocadTest, reads_ringmesh_models) {
    GM_REQUIRE_DATA("ringmesh-models");
    const fs::path root = shared_data() / "ringmesh-models";
    struct Expect {
        const char* file;
        std::size_t patches, regions, points, triangles, surfaces;
    };
    for (const Expect& e :
         {Expect{"modelA1.ml", 21, 5, 5118, 7932, 9}, Expect{"modelA2.ml", 61, 13, 13234, 16346, 6},
          Expect{"modelA4.ml", 55, 9, 13956 + 14046, 48903, 11}}) {
        SCOPED_TRACE(e.file);
        const RawModel raw = parse_file(root / e.file);
        EXPECT_EQ(raw.patches.size(), e.patches);
        EXPECT_EQ(raw.regions.size(), e.regions);
        EXPECT_EQ(raw.points.size(), e.points);
        EXPECT_EQ(triangle_count(raw), e.triangles);
        EXPECT_EQ(raw.surfaces.size(), e.surfaces);
        EXPECT_EQ(raw.meta.name, fs::path(e.file).stem().string());
        EXPECT_TRUE(raw.meta.z_positive_down);
        std::size_t universes = 0;
        for (const Region& r : raw.regions) {
            universes += r.is_universe ? 1 : 0;
            EXPECT_FALSE(r.sides.empty()) << r.name;
        }
        EXPECT_EQ(universes, 1u);
        for (const RawPatch& p : raw.patches) {
            EXPECT_GT(p.id, 0);  // every part got its header TFACE id
        }
    }
}

TEST(GocadTest, model3d_sign_convention_matches_geometry) {
    // The evidence for the sign convention documented in gocad.cpp: the box of modelA1 encloses
    // a positive volume (normals outwards) and the universe lists every box part with '-', so
    // '-' is the side the normals point to (front = true).
    GM_REQUIRE_DATA("ringmesh-models/modelA1.ml");
    const fs::path file = shared_data() / "ringmesh-models" / "modelA1.ml";
    const RawModel raw = parse_file(file);
    const Region* universe = nullptr;
    for (const Region& r : raw.regions) {
        if (r.is_universe) {
            universe = &r;
        }
    }
    ASSERT_NE(universe, nullptr);
    EXPECT_EQ(universe->sides.size(), 18u);
    std::set<int> box;
    for (const RegionSide& s : universe->sides) {
        EXPECT_TRUE(s.front);
        box.insert(s.patch);
    }
    const double volume = signed_volume(raw, box);
    EXPECT_GT(volume, 0.0);
    EXPECT_NEAR(volume, 16240.374 * 9400.021 * 5084.693, 1e-3 * volume);
}

TEST(GocadTest, reads_ringmesh_atom_cubes) {
    GM_REQUIRE_DATA("ringmesh-models");
    const fs::path root = shared_data() / "ringmesh-models";
    for (const char* f : {"split_cube.ml", "non_split_cube.ml", "not_sealed_cube.ml"}) {
        SCOPED_TRACE(f);
        const RawModel raw = parse_file(root / f);
        EXPECT_FALSE(raw.surfaces.empty());
        EXPECT_FALSE(raw.regions.empty());
    }
}

TEST(GocadTest, reads_opengeode_format_tests) {
    GM_REQUIRE_DATA("opengeode-format-tests/tests/data");
    const fs::path root = shared_data() / "opengeode-format-tests" / "tests" / "data";
    {
        const RawModel raw = parse_file(root / "2triangles.ts");
        ASSERT_EQ(raw.surfaces.size(), 1u);
        EXPECT_EQ(raw.points.size(), 4u);
        EXPECT_EQ(triangle_count(raw), 2u);
        EXPECT_EQ(raw.meta.crs, "Default");
        EXPECT_FALSE(raw.meta.z_positive_down);
    }
    {
        const RawModel raw = parse_file(root / "Fault_without_crs.ts");
        ASSERT_EQ(raw.surfaces.size(), 1u);
        EXPECT_EQ(raw.surfaces[0].name, "Fault");
        EXPECT_EQ(raw.points.size(), 189u);
        EXPECT_EQ(triangle_count(raw), 324u);
        EXPECT_EQ(raw.meta.crs, "");
    }
    {
        const RawModel raw = parse_file(root / "ts-2props.ts");
        ASSERT_EQ(raw.surfaces.size(), 1u);
        EXPECT_EQ(raw.points.size(), 4u);
        EXPECT_EQ(raw.surfaces[0].attribute_names,
                  (std::vector<std::string>{"default property", "def-prop"}));
        EXPECT_EQ(raw.point_attributes.at("def-prop").size(), 4u);
        EXPECT_EQ(raw.point_attributes.at("def-prop")[0], -99999.0);
        EXPECT_TRUE(raw.meta.z_positive_down);
        EXPECT_EQ(raw.meta.crs, "Pdgm_Epic Local");
    }
    {
        const RawModel raw = parse_file(root / "surf2d.ts");
        ASSERT_EQ(raw.surfaces.size(), 1u);
        EXPECT_EQ(raw.patches.size(), 3u);
        std::set<int> used(raw.surfaces[0].triangle_patch.begin(),
                           raw.surfaces[0].triangle_patch.end());
        EXPECT_EQ(used.size(), 3u);
    }
    {
        const RawModel raw = parse_file(root / "surf2d_multi.ts");
        ASSERT_EQ(raw.surfaces.size(), 2u);
        EXPECT_EQ(raw.patches.size(), 6u);
        EXPECT_NE(raw.surfaces[0].name, raw.surfaces[1].name);
    }
    {
        const RawModel raw = parse_file(root / "sgrid_tsurf.ts");
        ASSERT_EQ(raw.surfaces.size(), 1u);
        EXPECT_EQ(raw.surfaces[0].name, "FractureSet_N20_1fract_visualisation");
        EXPECT_GT(triangle_count(raw), 0u);
    }
    // The VSet and Well files hold no TSurf: a clear error, not a crash.
    EXPECT_THROW(parse_file(root / "points.vs"), IoError);
    EXPECT_THROW(parse_file(root / "test.wl"), IoError);
}

TEST(GocadTest, reads_drogon_fault_with_cnxyz) {
    GM_REQUIRE_DATA("equinor-drogon/surfaces/drogon/3/F5.ts");
    const fs::path file = shared_data() / "equinor-drogon" / "surfaces" / "drogon" / "3" / "F5.ts";
    const RawModel raw = parse_file(file);
    ASSERT_EQ(raw.surfaces.size(), 1u);
    EXPECT_EQ(raw.surfaces[0].name, "F5");
    EXPECT_EQ(raw.points.size(), 44u);
    EXPECT_EQ(triangle_count(raw), 65u);
    EXPECT_TRUE(raw.meta.z_positive_down);
}

// ---------------------------------------------------------------------------------------------
// Writers

// Per surface name: face count and the sorted set of its vertex attributes.
std::map<std::string, std::size_t> faces_by_surface(const Model& m) {
    std::map<std::string, std::size_t> out;
    for (const Surface& s : m.surfaces) {
        out[s.name] = s.face_count();
    }
    return out;
}

TEST(GocadTest, write_ts_round_trip) {
    const RawModel raw = parse_text(R"(GOCAD TSurf 1
HEADER {
name: with props
}
GOCAD_ORIGINAL_COORDINATE_SYSTEM
NAME "My CRS"
AXIS_NAME X Y Z
AXIS_UNIT ft ft ft
ZPOSITIVE Depth
END_ORIGINAL_COORDINATE_SYSTEM
GEOLOGICAL_TYPE top
PROPERTIES t
TFACE
PVRTX 1 0.1 0.2 1000.3000000000001 1.25
PVRTX 2 1.1 0.2 1000.3 2.5
PVRTX 3 0.1 1.2 1000.3 3.75
TRGL 1 2 3
TFACE
PVRTX 4 1.1 1.2 1000.3 5
TRGL 2 4 3
END
GOCAD TSurf 1
HEADER {
name: plain
}
GEOLOGICAL_TYPE normal_fault
TFACE
VRTX 1 0 0 0
VRTX 2 1 0 0
VRTX 3 0 0 1
TRGL 1 2 3
END
)");
    const Model model = assemble(raw);
    std::ostringstream out;
    write_ts(model, out);
    const RawModel back = parse_text(out.str(), "back.ts");
    ASSERT_EQ(back.surfaces.size(), 2u);
    EXPECT_EQ(back.surfaces[0].name, "with props");
    EXPECT_EQ(back.surfaces[1].name, "plain");
    EXPECT_EQ(back.surfaces[0].info.at("gocad_type"), "top");
    EXPECT_EQ(back.surfaces[1].kind, SurfaceKind::fault);
    EXPECT_EQ(back.meta.crs, "My CRS");
    EXPECT_EQ(back.meta.units, "ft");
    EXPECT_TRUE(back.meta.z_positive_down);
    EXPECT_EQ(back.patches.size(), 3u);
    EXPECT_EQ(back.surfaces[0].triangles.size(), 2u);
    // Shared vertices are written once per surface: 4 + 3 points.
    EXPECT_EQ(back.points.size(), 7u);
    EXPECT_EQ(back.surfaces[0].attribute_names, (std::vector<std::string>{"t"}));
    // Exact coordinates and attribute values.
    std::set<std::array<double, 4>> in_values, out_values;
    for (std::size_t i = 0; i < 4; ++i) {
        in_values.insert({raw.points[i][0], raw.points[i][1], raw.points[i][2],
                          raw.point_attributes.at("t")[i]});
        out_values.insert({back.points[i][0], back.points[i][1], back.points[i][2],
                           back.point_attributes.at("t")[i]});
    }
    EXPECT_EQ(in_values, out_values);

    // Deterministic: writing the re-read model gives the same bytes.
    std::ostringstream again;
    write_ts(assemble(back), again);
    EXPECT_EQ(out.str(), again.str());
}

TEST(GocadTest, write_ml_round_trip_keeps_regions_and_patches) {
    GM_REQUIRE_DATA("ringmesh-models/modelA1.ml");
    const fs::path file = shared_data() / "ringmesh-models" / "modelA1.ml";
    const Model model = assemble(parse_file(file));
    std::ostringstream out;
    write_ml(model, out);
    const RawModel back = parse_text(out.str(), "back.ml");
    const Model again = assemble(back);

    EXPECT_EQ(again.meta.name, model.meta.name);
    EXPECT_EQ(again.meta.z_positive_down, model.meta.z_positive_down);
    EXPECT_EQ(faces_by_surface(again), faces_by_surface(model));
    EXPECT_EQ(again.patches.size(), model.patches.size());
    ASSERT_EQ(again.regions.size(), model.regions.size());
    // Regions: same names, same number of sides, same fronts (patches renumbered in order).
    std::map<int, std::size_t> faces_of_patch_before, faces_of_patch_after;
    for (const Surface& s : model.surfaces) {
        for (auto f : s.mesh.faces()) {
            ++faces_of_patch_before[s.mesh.property(s.prop.patch, f)];
        }
    }
    for (const Surface& s : again.surfaces) {
        for (auto f : s.mesh.faces()) {
            ++faces_of_patch_after[s.mesh.property(s.prop.patch, f)];
        }
    }
    for (std::size_t i = 0; i < model.regions.size(); ++i) {
        const Region& a = model.regions[i];
        const Region& b = again.regions[i];
        SCOPED_TRACE(a.name);
        EXPECT_EQ(a.name, b.name);
        EXPECT_EQ(a.is_universe, b.is_universe);
        ASSERT_EQ(a.sides.size(), b.sides.size());
        for (std::size_t k = 0; k < a.sides.size(); ++k) {
            EXPECT_EQ(a.sides[k].front, b.sides[k].front);
            EXPECT_EQ(faces_of_patch_before[a.sides[k].patch],
                      faces_of_patch_after[b.sides[k].patch]);
        }
    }

    // Writing the re-read model reproduces the file byte for byte.
    std::ostringstream out2;
    write_ml(again, out2);
    EXPECT_EQ(out.str(), out2.str());
}

TEST(GocadTest, write_ml_without_regions_is_valid) {
    const Model model = assemble(parse_text(kTwoTriangles, "sheet.ts"));
    std::ostringstream out;
    write_ml(model, out);
    EXPECT_EQ(out.str().find("REGION"), std::string::npos);
    const RawModel back = parse_text(out.str(), "sheet.ml");
    EXPECT_EQ(back.surfaces.size(), 1u);
    EXPECT_EQ(back.patches.size(), 1u);
    EXPECT_EQ(back.patches[0].id, 1);
    EXPECT_TRUE(back.regions.empty());
    EXPECT_EQ(triangle_count(back), 2u);
}

}  // namespace
}  // namespace geomesh

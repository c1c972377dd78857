#include "geomesh/io/cube.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "geomesh/core/error.h"
#include "support/data.h"

using namespace geomesh;

namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
    const fs::path dir =
        fs::temp_directory_path() / ("geomesh_cube_test_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    return dir / name;
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

// Value of cell (i, j, k) in the generated cubes: distinct, exact in every dtype used.
double cell_value(std::int64_t i, std::int64_t j, std::int64_t k) {
    return static_cast<double>(i + 5 * j + 20 * k);
}

template <class T>
void put(std::ofstream& out, double v, bool big) {
    T t = static_cast<T>(v);
    unsigned char b[sizeof(T)];
    std::memcpy(b, &t, sizeof(T));
    if (big != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
    out.write(reinterpret_cast<const char*>(b), sizeof(T));
}

// A 5 x 4 x 3 raw cube with its sidecar, in the given dtype, byte order and file order.
fs::path raw_cube(const std::string& dtype, bool big, bool x_fastest) {
    const std::string stem = "c_" + dtype + (big ? "_be" : "_le") + (x_fastest ? "_x" : "_z");
    std::ofstream out(scratch(stem + ".raw"), std::ios::binary);
    const int nx = 5, ny = 4, nz = 3;
    auto emit = [&](double v) {
        if (dtype == "uint8") put<std::uint8_t>(out, v, big);
        if (dtype == "int16") put<std::int16_t>(out, v, big);
        if (dtype == "int32") put<std::int32_t>(out, v, big);
        if (dtype == "float32") put<float>(out, v, big);
        if (dtype == "float64") put<double>(out, v, big);
    };
    if (x_fastest) {
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) emit(cell_value(i, j, k));
    } else {
        for (int i = 0; i < nx; ++i)
            for (int j = 0; j < ny; ++j)
                for (int k = 0; k < nz; ++k) emit(cell_value(i, j, k));
    }
    out.close();
    const fs::path side = scratch(stem + ".json");
    write_text(side, R"({"dims": [5, 4, 3], "origin": [100, 200, -50], "spacing": [10, 20, 5],
        "dtype": ")" + dtype +
                         R"(", "endian": ")" + (big ? "big" : "little") + R"(", "order": ")" +
                         (x_fastest ? "x-fastest" : "z-fastest") + R"(", "properties": {"vp": ")" +
                         stem + R"(.raw"}})");
    return side;
}

}  // namespace

TEST(CubeTest, raw_cubes_read_back_in_every_dtype_byte_order_and_file_order) {
    for (const char* dtype : {"uint8", "int16", "int32", "float32", "float64"}) {
        for (bool big : {false, true}) {
            for (bool x_fastest : {true, false}) {
                const fs::path side = raw_cube(dtype, big, x_fastest);
                const CubeHeader h = read_cube_header(side.string());
                EXPECT_EQ(h.format, "raw");
                EXPECT_EQ(h.dims, (std::array<std::int64_t, 3>{5, 4, 3}));
                EXPECT_EQ(h.centre(1, 2, 2), Vec3(110, 240, -40));
                ASSERT_EQ(h.properties.size(), 1u);
                EXPECT_EQ(to_string(h.properties[0].dtype), std::string(dtype));
                CubeReadStats st;
                const std::vector<double> v = read_cube_values(h, "vp", &st);
                ASSERT_EQ(v.size(), 60u);
                for (int k = 0; k < 3; ++k)
                    for (int j = 0; j < 4; ++j)
                        for (int i = 0; i < 5; ++i)
                            ASSERT_EQ(v[static_cast<std::size_t>(i + 5 * (j + 4 * k))],
                                      cell_value(i, j, k))
                                << side << " at " << i << "," << j << "," << k;
                EXPECT_EQ(st.values, 60u);
                EXPECT_EQ(st.min, 0.0);
                EXPECT_EQ(st.max, cell_value(4, 3, 2));
            }
        }
    }
}

TEST(CubeTest, slabs_cover_every_layer_once) {
    const CubeHeader h = read_cube_header(raw_cube("float32", false, false).string());
    std::vector<int> seen(3, 0);
    read_cube_slabs(h, "vp", 2,
                    [&](std::int64_t k0, std::int64_t nk, const std::vector<double>& v) {
                        ASSERT_EQ(v.size(), static_cast<std::size_t>(20 * nk));
                        for (std::int64_t k = k0; k < k0 + nk; ++k) {
                            ++seen[static_cast<std::size_t>(k)];
                            EXPECT_EQ(v[static_cast<std::size_t>(3 + 5 * (1 + 4 * (k - k0)))],
                                      cell_value(3, 1, k));
                        }
                    });
    EXPECT_EQ(seen, (std::vector<int>{1, 1, 1}));
}

TEST(CubeTest, nan_and_the_no_data_value_are_no_data) {
    std::ofstream out(scratch("nd.raw"), std::ios::binary);
    for (float f : {1.0f, NAN, -999.0f, 4.0f}) put<float>(out, f, false);
    out.close();
    write_text(scratch("nd.json"), R"({"dims": [4, 1, 1], "origin": [0, 0, 0], "spacing": [1, 1, 1],
        "dtype": "float32", "no_data": -999, "properties": {"v": "nd.raw"}})");
    const CubeHeader h = read_cube_header(scratch("nd.json").string());
    CubeReadStats st;
    const std::vector<double> v = read_cube_values(h, "", &st);
    EXPECT_EQ(st.nan, 1u);
    EXPECT_EQ(st.no_data, 1u);
    EXPECT_EQ(st.min, 1.0);
    EXPECT_EQ(st.max, 4.0);
    EXPECT_TRUE(std::isnan(v[1]) && std::isnan(v[2]));
}

TEST(CubeTest, bad_sidecars_are_refused_with_the_file_and_what_is_wrong) {
    std::ofstream(scratch("b.raw"), std::ios::binary).write("abcdefgh", 8);  // 2 float32
    auto refused = [&](const std::string& json, const std::string& expect) {
        write_text(scratch("b.json"), json);
        try {
            read_cube_header(scratch("b.json").string());
            ADD_FAILURE() << "accepted: " << json;
        } catch (const Error& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find("b.json"), std::string::npos) << what;
            EXPECT_NE(what.find(expect), std::string::npos) << what;
        }
    };
    const std::string ok =
        R"("origin": [0, 0, 0], "spacing": [1, 1, 1], "properties": {"v": "b.raw"})";
    refused(R"({"dims": [3, 1, 1], )" + ok + "}", "truncated");
    refused(R"({"dims": [1, 1, 1], )" + ok + "}", "disagree with the file");
    refused(R"({"dims": [2, 1, 1], "dtype": "float16", )" + ok + "}", "unknown dtype 'float16'");
    refused(R"({"dims": [2, 1, 1], "colour": 1, )" + ok + "}", "unknown key 'colour'");
    refused(R"({"dims": [2, 0, 1], )" + ok + "}", "'dims' must be three positive integers");
    refused(R"({"dims": [2, 1, 1], "order": "y-fastest", )" + ok + "}", "'order'");
    refused(
        R"({"dims": [2, 1, 1], "origin": [0, 0], "spacing": [1, 1, 1], "properties": {"v": "b.raw"}})",
        "'origin' must be an array of three numbers");
    refused(
        R"({"dims": [2, 1, 1], "origin": [0, 0, 0], "spacing": [1, 1, 1], "properties": {"v": "none.raw"}})",
        "cannot read its file");
    refused(R"({"dims": [2, 1, 1] )", "not valid JSON");
    // A declared size that no memory could hold is refused from the file size, before anything
    // is allocated.
    refused(R"({"dims": [10000, 10000, 1000], )" + ok + "}", "truncated");
    refused(R"({"dims": [1e7, 1e7, 1e7], )" + ok + "}", "more than any cube");
}

TEST(CubeTest, a_cube_too_large_for_memory_is_refused_before_allocating) {
    const CubeHeader h = read_cube_header(raw_cube("uint8", false, true).string());
    EXPECT_THROW(read_cube_values(h, "vp", nullptr, 100), InvalidInput);  // 60 cells = 480 bytes
    EXPECT_NO_THROW(read_cube_values(h, "vp", nullptr, 480));
    EXPECT_THROW(h.property("vs"), InvalidInput);
}

TEST(CubeTest, a_voxet_with_a_truncated_property_file_is_refused) {
    std::ofstream(scratch("t@@"), std::ios::binary).write("abcd", 4);
    write_text(scratch("t.vo"),
               "GOCAD Voxet 1\nAXIS_O 0 0 0\nAXIS_U 1 0 0\nAXIS_V 0 1 0\n"
               "AXIS_W 0 0 1\nAXIS_N 2 2 2\nPROPERTY 1 v\nPROP_ESIZE 1 4\n"
               "PROP_ETYPE 1 IEEE\nPROP_FILE 1 t@@\nEND\n");
    try {
        read_cube_header(scratch("t.vo").string());
        ADD_FAILURE() << "accepted";
    } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find("8 values of 4 bytes"), std::string::npos) << e.what();
    }
    write_text(scratch("n.vo"), "GOCAD TSurf 1\n");
    EXPECT_THROW(read_cube_header(scratch("n.vo").string()), IoError);
}

TEST(CubeRealDataTest, scec_gfm_region_voxet) {
    const std::string file = "scec-gfm/model/GFM/GFM_box_10x10x1km_forPhil.vo";
    GM_REQUIRE_DATA(file);
    const CubeHeader h = read_cube_header((test::shared_data() / file).string());
    // SOURCE.md: 96 x 86 x 105 nodes (cell centres), 10 km x 10 km x 1 km, from (-50 km, 3300 km,
    // -100 km), big-endian float32, U fastest.
    EXPECT_EQ(h.dims, (std::array<std::int64_t, 3>{96, 86, 105}));
    EXPECT_EQ(h.origin, Vec3(-50000, 3300000, -100000));
    EXPECT_EQ(h.step[0], Vec3(10000, 0, 0));
    EXPECT_EQ(h.step[1], Vec3(0, 10000, 0));
    EXPECT_EQ(h.step[2], Vec3(0, 0, 1000));
    EXPECT_EQ(h.centre(95, 85, 104), Vec3(900000, 4150000, 4000));
    ASSERT_EQ(h.properties.size(), 2u);
    CubeReadStats st;
    const std::vector<double> ids = read_cube_values(h, "regionID", &st);
    EXPECT_EQ(st.values, 866880u);
    EXPECT_EQ(st.nan + st.no_data, 0u);
    EXPECT_EQ(st.min, 1.0);
    EXPECT_EQ(st.max, 41.0);
    std::map<double, std::size_t> labels;
    for (double v : ids) {
        EXPECT_EQ(v, std::round(v));
        ++labels[v];
    }
    EXPECT_EQ(labels.size(), 41u);
    const CubeReadStats t = read_cube_slabs(h, "temp_median", 10, [](auto, auto, const auto&) {});
    EXPECT_EQ(t.no_data, 33024u);  // SOURCE.md: 33,024 nodes of no-data (-99999)
    EXPECT_NEAR(t.min, 20.0, 1e-4);
    EXPECT_NEAR(t.max, 1316.4, 1e-3);
}

TEST(CubeRealDataTest, small_segy_cube_geometry_from_its_trace_headers) {
    const std::string file = "xtgeo-segy-small/cubes/etc/ex2_complete_3d_75x71x26.segy";
    GM_REQUIRE_DATA(file);
    const CubeHeader h = read_cube_header((test::shared_data() / file).string());
    // SOURCE.md: 75 inlines x 71 crosslines, 26 samples at 4 ms, IEEE float (format 5), CDP X/Y
    // about 449850-450725 E, 6808388-6809313 N.
    EXPECT_EQ(h.format, "segy");
    EXPECT_EQ(h.dims, (std::array<std::int64_t, 3>{75, 71, 26}));
    EXPECT_EQ(h.step[2], Vec3(0, 0, 4));
    EXPECT_TRUE(h.z_positive_down);
    ASSERT_EQ(h.properties.size(), 1u);
    EXPECT_EQ(h.properties[0].dtype, CubeDtype::float32);
    for (std::int64_t i : {0, 74}) {
        for (std::int64_t j : {0, 70}) {
            const Vec3 c = h.centre(i, j, 0);
            EXPECT_GE(c[0], 449840.0);
            EXPECT_LE(c[0], 450735.0);
            EXPECT_GE(c[1], 6808380.0);
            EXPECT_LE(c[1], 6809320.0);
        }
    }
    // The corners span the survey: it is not one line.
    EXPECT_GT((h.centre(74, 70, 0) - h.centre(0, 0, 0)).norm(), 800.0);
    CubeReadStats st;
    const std::vector<double> v = read_cube_values(h, "", &st);
    EXPECT_EQ(st.values, 75u * 71u * 26u);
    EXPECT_EQ(st.nan, 0u);
    EXPECT_LT(st.min, 0.0);
    EXPECT_GT(st.max, 0.0);
    // The same z scale turns the time axis into depth-like units.
    CubeHeaderOptions o;
    o.z_scale = 2.5;
    EXPECT_EQ(read_cube_header((test::shared_data() / file).string(), o).step[2], Vec3(0, 0, 10));
}

TEST(CubeTest, ibm_floats_convert) {
    // 0xC276A000 is -118.625 in IBM single precision (the classic example); 0x41100000 is 1.0.
    std::ofstream out(scratch("ibm.raw"), std::ios::binary);
    const unsigned char bytes[] = {0xC2, 0x76, 0xA0, 0x00, 0x41, 0x10, 0x00, 0x00};
    out.write(reinterpret_cast<const char*>(bytes), 8);
    out.close();
    write_text(scratch("ibm.json"),
               R"({"dims": [2, 1, 1], "origin": [0, 0, 0], "spacing": [1, 1, 1],
        "dtype": "ibm32", "endian": "big", "properties": {"v": "ibm.raw"}})");
    const std::vector<double> v =
        read_cube_values(read_cube_header(scratch("ibm.json").string()), "");
    EXPECT_EQ(v, (std::vector<double>{-118.625, 1.0}));
}

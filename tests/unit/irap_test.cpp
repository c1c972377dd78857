// Tests of the Irap/ROXAR binary grid reader (.gri, io.h parse_irap).

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "geomesh/core/assemble.h"
#include "geomesh/core/error.h"
#include "geomesh/io/io.h"
#include "geomesh/quality.h"
#include "support/data.h"
#include "support/shapes.h"

namespace geomesh {
namespace {

namespace fs = std::filesystem;

using test::shared_data;

constexpr float kUndef = 9999900.0f;

RawModel parse_path(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw IoError("cannot open " + path.string());
    }
    return parse_irap(in, path.string());
}

// --- Writing synthetic grids: big-endian Fortran records. ---------------------------------

void put_u32(std::string& out, std::uint32_t v) {
    out.push_back(static_cast<char>(v >> 24));
    out.push_back(static_cast<char>(v >> 16));
    out.push_back(static_cast<char>(v >> 8));
    out.push_back(static_cast<char>(v));
}
void put_i32(std::string& out, std::int32_t v) { put_u32(out, static_cast<std::uint32_t>(v)); }
void put_f32(std::string& out, float v) { put_u32(out, std::bit_cast<std::uint32_t>(v)); }

// One record: length, payload, length.
void put_record(std::string& out, const std::string& payload) {
    put_i32(out, static_cast<std::int32_t>(payload.size()));
    out += payload;
    put_i32(out, static_cast<std::int32_t>(payload.size()));
}

struct Grid {
    std::int32_t id = -996;
    std::int32_t nx = 0, ny = 0;
    float xori = 1000.0f, yori = 2000.0f, xinc = 10.0f, yinc = 20.0f, rotation_deg = 0.0f;
    std::vector<float> values;   // i fastest
    std::size_t per_record = 0;  // values per data record; 0 = one row
};

std::string encode(const Grid& g) {
    std::string out;
    std::string r1;
    put_i32(r1, g.id);
    put_i32(r1, g.ny);
    put_f32(r1, g.xori);
    put_f32(r1, g.xori + static_cast<float>(g.nx - 1) * g.xinc);
    put_f32(r1, g.yori);
    put_f32(r1, g.yori + static_cast<float>(g.ny - 1) * g.yinc);
    put_f32(r1, g.xinc);
    put_f32(r1, g.yinc);
    put_record(out, r1);
    std::string r2;
    put_i32(r2, g.nx);
    put_f32(r2, g.rotation_deg);
    put_f32(r2, g.xori);
    put_f32(r2, g.yori);
    put_record(out, r2);
    std::string r3;
    for (int k = 0; k < 7; ++k) {
        put_i32(r3, 0);
    }
    put_record(out, r3);
    const std::size_t per = g.per_record ? g.per_record : static_cast<std::size_t>(g.nx);
    for (std::size_t k = 0; k < g.values.size(); k += per) {
        std::string r;
        for (std::size_t m = k; m < std::min(k + per, g.values.size()); ++m) {
            put_f32(r, g.values[m]);
        }
        put_record(out, r);
    }
    return out;
}

// A grid of nx x ny nodes with depth 1500 + i + 2 j.
Grid plain_grid(int nx, int ny) {
    Grid g;
    g.nx = nx;
    g.ny = ny;
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            g.values.push_back(1500.0f + static_cast<float>(i + 2 * j));
        }
    }
    return g;
}

fs::path write_file(const std::string& name, const std::string& bytes) {
    const fs::path dir = fs::path(testing::TempDir()) / "geomesh_irap_test";
    fs::create_directories(dir);
    const fs::path p = dir / name;
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    EXPECT_TRUE(out.good()) << p;
    return p;
}

RawModel parse_bytes(const std::string& name, const std::string& bytes) {
    return parse_path(write_file(name, bytes));
}

// The IoError message of parsing `bytes` as file `name` ("" when nothing was thrown).
std::string parse_error(const std::string& name, const std::string& bytes) {
    const fs::path p = write_file(name, bytes);
    try {
        parse_path(p);
    } catch (const IoError& e) {
        return e.what();
    }
    return {};
}

// Edges of the triangles that one triangle only uses (the open boundary in index space).
std::size_t open_edges(const RawSurface& s) {
    std::multiset<std::pair<int, int>> edges;
    for (const auto& t : s.triangles) {
        for (int k = 0; k < 3; ++k) {
            const int a = t[static_cast<std::size_t>(k)];
            const int b = t[static_cast<std::size_t>((k + 1) % 3)];
            edges.insert({std::min(a, b), std::max(a, b)});
        }
    }
    std::size_t n = 0;
    for (auto it = edges.begin(); it != edges.end(); it = edges.upper_bound(*it)) {
        n += edges.count(*it) == 1 ? 1 : 0;
    }
    return n;
}

double normal_z(const RawModel& raw, const std::array<int, 3>& t) {
    const Vec3& a = raw.points[static_cast<std::size_t>(t[0])];
    const Vec3& b = raw.points[static_cast<std::size_t>(t[1])];
    const Vec3& c = raw.points[static_cast<std::size_t>(t[2])];
    return ((b - a) % (c - a))[2];
}

double angle_deg(const Vec3& from, const Vec3& to) {
    return std::atan2(to[1] - from[1], to[0] - from[0]) * 180.0 / std::numbers::pi;
}

// --- Real grids. ----------------------------------------------------------------------------

const char* const kDrogon[] = {"01_topvolantis", "02_toptherys", "03_topvolon", "04_basevolantis"};

fs::path drogon_path(const char* stem) {
    return shared_data() / "equinor-drogon/surfaces/drogon/1" / (std::string(stem) + ".gri");
}

TEST(IrapTest, drogon_horizons_are_fully_defined_rotated_grids) {
    GM_REQUIRE_DATA("equinor-drogon/surfaces/drogon/1");
    constexpr int kNx = 175, kNy = 275;
    for (const char* stem : kDrogon) {
        SCOPED_TRACE(stem);
        const RawModel raw = parse_path(drogon_path(stem));
        ASSERT_EQ(raw.surfaces.size(), 1u);
        const RawSurface& s = raw.surfaces.front();
        EXPECT_EQ(s.name, stem);
        EXPECT_EQ(raw.meta.name, stem);
        EXPECT_EQ(s.kind, SurfaceKind::horizon);
        EXPECT_TRUE(raw.meta.z_positive_down);
        ASSERT_EQ(raw.patches.size(), 1u);
        EXPECT_EQ(s.triangle_patch.size(), s.triangles.size());
        EXPECT_EQ(s.info.at("irap_ncol"), "175");
        EXPECT_EQ(s.info.at("irap_nrow"), "275");
        ASSERT_EQ(raw.points.size(), static_cast<std::size_t>(kNx * kNy));
        EXPECT_EQ(s.triangles.size(), 2u * (kNx - 1) * (kNy - 1));
        EXPECT_EQ(open_edges(s), 2u * ((kNx - 1) + (kNy - 1)));

        double zmin = std::numeric_limits<double>::max(), zmax = -zmin;
        for (const Vec3& p : raw.points) {
            zmin = std::min(zmin, p[2]);
            zmax = std::max(zmax, p[2]);
        }
        EXPECT_GT(zmin, 1550.0);  // depth, positive down, kept as read
        EXPECT_LT(zmax, 2006.0);
        EXPECT_GT(zmax - zmin, 300.0);

        // All nodes are defined, so point k is node (k % nx, k / nx).
        const Vec3& origin = raw.points[0];
        EXPECT_DOUBLE_EQ(origin[0], 461500.0);
        EXPECT_DOUBLE_EQ(origin[1], 5926500.0);
        const Vec3& i_end = raw.points[kNx - 1];                                    // node (174, 0)
        const Vec3& j_end = raw.points[static_cast<std::size_t>(kNx) * (kNy - 1)];  // (0, 274)
        EXPECT_NEAR(angle_deg(origin, i_end), 30.0, 1e-6);   // i axis at 30 deg
        EXPECT_NEAR(angle_deg(origin, j_end), 120.0, 1e-6);  // j axis perpendicular, anticlockwise
        const double xinc = static_cast<float>(std::stod(s.info.at("irap_xinc")));
        const double yinc = static_cast<float>(std::stod(s.info.at("irap_yinc")));
        EXPECT_NEAR(xinc, 40.0, 0.5);
        EXPECT_NEAR(yinc, 40.0, 0.5);
        const double c = std::cos(std::numbers::pi / 6.0), sn = 0.5;
        EXPECT_NEAR(i_end[0], 461500.0 + (kNx - 1) * xinc * c, 1e-6);
        EXPECT_NEAR(i_end[1], 5926500.0 + (kNx - 1) * xinc * sn, 1e-6);
        // The far corner (174, 274).
        const Vec3& far = raw.points.back();
        EXPECT_NEAR(far[0], 461500.0 + (kNx - 1) * xinc * c - (kNy - 1) * yinc * sn, 1e-6);
        EXPECT_NEAR(far[1], 5926500.0 + (kNx - 1) * xinc * sn + (kNy - 1) * yinc * c, 1e-6);

        // Triangles are anticlockwise in map view.
        for (const auto& t : s.triangles) {
            ASSERT_GT(normal_z(raw, t), 0.0);
        }
    }
}

TEST(IrapTest, drogon_assembles_into_a_valid_open_surface) {
    GM_REQUIRE_DATA("equinor-drogon/surfaces/drogon/1");
    AssembleReport report;
    const Model model = assemble(parse_path(drogon_path("01_topvolantis")), {}, &report);
    test::expect_valid(model);
    ASSERT_EQ(model.surfaces.size(), 1u);
    EXPECT_EQ(model.surfaces.front().kind, SurfaceKind::horizon);
    EXPECT_EQ(model.surfaces.front().vertex_count(), 175u * 275u);
    EXPECT_EQ(model.face_count(), 2u * 174u * 274u);
    EXPECT_TRUE(model.meta.z_positive_down);
    EXPECT_EQ(report.degenerate_triangles, 0u);
    EXPECT_EQ(report.duplicate_triangles, 0u);
    EXPECT_EQ(report.reoriented_triangles, 0u);
    EXPECT_EQ(report.split_vertices, 0u);
    EXPECT_EQ(report.unused_points, 0u);
    EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
    const EdgeCounts e = model_edge_counts(model);
    EXPECT_EQ(e.open, 2u * (174u + 274u));
    EXPECT_EQ(e.non_manifold, 0u);
}

TEST(IrapTest, reek_leaves_undefined_nodes_out) {
    GM_REQUIRE_DATA("equinor-reek/surfaces/reek/2/01_topreek_rota.gri");
    const RawModel raw =
        parse_path(shared_data() / "equinor-reek/surfaces/reek/2/01_topreek_rota.gri");
    ASSERT_EQ(raw.surfaces.size(), 1u);
    const RawSurface& s = raw.surfaces.front();
    EXPECT_EQ(s.name, "01_topreek_rota");
    EXPECT_EQ(s.info.at("irap_ncol"), "554");
    EXPECT_EQ(s.info.at("irap_nrow"), "451");
    const double rot = std::stod(s.info.at("irap_rotation_deg"));
    EXPECT_NEAR(rot, 140.0, 1e-4);

    // Every point is used, and they are the defined nodes: 554 x 451 minus the undefined ones.
    std::vector<char> used(raw.points.size(), 0);
    for (const auto& t : s.triangles) {
        for (int p : t) {
            ASSERT_GE(p, 0);
            ASSERT_LT(static_cast<std::size_t>(p), raw.points.size());
            used[static_cast<std::size_t>(p)] = 1;
        }
    }
    EXPECT_EQ(std::count(used.begin(), used.end(), 1), 554 * 451 - 71003);
    EXPECT_EQ(raw.points.size(), 554u * 451u - 71003u);
    EXPECT_LT(s.triangles.size(), 2u * 553u * 450u);

    // Each point sits on a node of the 20 m lattice rotated 140 deg about the origin.
    const double xori = std::stod(s.info.at("irap_xori"));
    const double yori = std::stod(s.info.at("irap_yori"));
    EXPECT_NEAR(xori, 468895.125, 1e-6);
    EXPECT_NEAR(yori, 5932889.5, 1e-6);
    const double a = rot * std::numbers::pi / 180.0;
    std::set<std::pair<long, long>> nodes;
    for (const Vec3& p : raw.points) {
        const double dx = p[0] - xori, dy = p[1] - yori;
        const double u = (dx * std::cos(a) + dy * std::sin(a)) / 20.0;
        const double v = (-dx * std::sin(a) + dy * std::cos(a)) / 20.0;
        ASSERT_NEAR(u, std::round(u), 1e-4);
        ASSERT_NEAR(v, std::round(v), 1e-4);
        ASSERT_GE(std::lround(u), 0);
        ASSERT_LT(std::lround(u), 554);
        ASSERT_GE(std::lround(v), 0);
        ASSERT_LT(std::lround(v), 451);
        nodes.insert({std::lround(u), std::lround(v)});
        ASSERT_GT(p[2], 1500.0);
        ASSERT_LT(p[2], 2000.0);
    }
    EXPECT_EQ(nodes.size(), raw.points.size());  // distinct nodes

    const Model model = assemble(raw);
    test::expect_valid(model);
    EXPECT_EQ(model_edge_counts(model).non_manifold, 0u);
}

// --- Synthetic grids. -----------------------------------------------------------------------

TEST(IrapTest, synthetic_grid_geometry_and_records_split_anywhere) {
    Grid g = plain_grid(4, 3);
    g.rotation_deg = 90.0f;
    g.per_record = 5;  // records straddle rows
    const RawModel raw = parse_bytes("split.gri", encode(g));
    ASSERT_EQ(raw.points.size(), 12u);
    EXPECT_EQ(raw.surfaces.front().triangles.size(), 12u);
    EXPECT_EQ(raw.surfaces.front().name, "split");
    // Node (i, j) rotated 90 deg: x = xori - j * yinc, y = yori + i * xinc.
    for (int j = 0; j < 3; ++j) {
        for (int i = 0; i < 4; ++i) {
            const Vec3& p = raw.points[static_cast<std::size_t>(j * 4 + i)];
            EXPECT_NEAR(p[0], 1000.0 - 20.0 * j, 1e-9);
            EXPECT_NEAR(p[1], 2000.0 + 10.0 * i, 1e-9);
            EXPECT_DOUBLE_EQ(p[2], 1500.0 + i + 2 * j);
        }
    }
    for (const auto& t : raw.surfaces.front().triangles) {
        EXPECT_GT(normal_z(raw, t), 0.0);
    }
}

TEST(IrapTest, undefined_nodes_make_holes) {
    // 4 x 3 nodes, node (1, 1) undefined: its four cells keep one triangle each, leaving a
    // diamond hole; the two other cells are full.
    Grid g = plain_grid(4, 3);
    g.values[1 * 4 + 1] = kUndef;
    RawModel raw = parse_bytes("hole.gri", encode(g));
    EXPECT_EQ(raw.points.size(), 11u);
    ASSERT_EQ(raw.surfaces.front().triangles.size(), 8u);
    EXPECT_EQ(open_edges(raw.surfaces.front()), 10u + 4u);
    for (const Vec3& p : raw.points) {
        EXPECT_LT(p[2], 2000.0);
    }
    const Model model = assemble(std::move(raw));
    test::expect_valid(model);
    EXPECT_EQ(model_edge_counts(model).open, 14u);

    // NaN, infinity and RMS's 1e30 are undefined too; a defined node no triangle can use
    // (node (0, 0) once (1, 0) and (0, 1) are gone) is left out.
    Grid h = plain_grid(4, 3);
    h.values[1] = std::numeric_limits<float>::quiet_NaN();
    h.values[4] = 1e30f;
    h.values[11] = std::numeric_limits<float>::infinity();
    const RawModel raw2 = parse_bytes("nan_holes.gri", encode(h));
    // Cells: (0,0) has 2 defined corners -> none; (1,0) 3; (2,0) 4; (0,1) 3; (1,1) 4; (2,1) 3.
    EXPECT_EQ(raw2.surfaces.front().triangles.size(), 7u);
    EXPECT_EQ(raw2.points.size(), 12u - 3u - 1u);
    for (const Vec3& p : raw2.points) {
        EXPECT_TRUE(std::isfinite(p[2]));
        EXPECT_LT(p[2], 2000.0);
    }
}

TEST(IrapTest, full_cells_split_along_the_shorter_diagonal) {
    // Cell corners a (0,0), b (1,0), c (1,1), d (0,1), as points 0, 1, 3, 2.
    auto diagonal = [](std::array<float, 4> z) {
        Grid g;
        g.nx = 2;
        g.ny = 2;
        g.xinc = 10.0f;
        g.yinc = 10.0f;
        g.values.assign(z.begin(), z.end());
        const RawModel raw = parse_bytes("diag.gri", encode(g));
        EXPECT_EQ(raw.surfaces.front().triangles.size(), 2u);
        std::set<int> common;
        const auto& t = raw.surfaces.front().triangles;
        for (int p : t[0]) {
            if (std::find(t[1].begin(), t[1].end(), p) != t[1].end()) {
                common.insert(p);
            }
        }
        return common;
    };
    EXPECT_EQ(diagonal({0, 0, 0, 0}), (std::set<int>{0, 3}));   // tie: a-c
    EXPECT_EQ(diagonal({0, 0, 0, 50}), (std::set<int>{1, 2}));  // a-c is long: b-d
    EXPECT_EQ(diagonal({0, 50, 0, 0}), (std::set<int>{0, 3}));  // b-d is long: a-c
}

TEST(IrapTest, mirrored_axes_keep_map_view_orientation) {
    Grid g = plain_grid(3, 3);
    g.yinc = -20.0f;  // xtgeo's yflip = -1
    const RawModel raw = parse_bytes("yflip.gri", encode(g));
    EXPECT_EQ(raw.surfaces.front().triangles.size(), 8u);
    EXPECT_NEAR(raw.points[3][1], 2000.0 - 20.0, 1e-9);  // node (0, 1)
    for (const auto& t : raw.surfaces.front().triangles) {
        EXPECT_GT(normal_z(raw, t), 0.0);
    }
}

// --- Malformed files: IoError naming the file and the record. ---------------------------------

void expect_io_error(const std::string& name, const std::string& bytes, const std::string& what) {
    SCOPED_TRACE(name);
    const std::string msg = parse_error(name, bytes);
    ASSERT_FALSE(msg.empty()) << "no IoError";
    EXPECT_NE(msg.find(name), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
}

// Offsets in a file written by encode(): payload of record 1 at 4, of record 2 at 44; record 4
// (the first data record, 4 + 4 x 4 + 4 bytes) starts at 100.
constexpr std::size_t kRec1 = 4, kRec2 = 44, kData = 100;

void overwrite_u32(std::string& bytes, std::size_t offset, std::uint32_t v) {
    std::string b;
    put_u32(b, v);
    bytes.replace(offset, 4, b);
}

TEST(IrapTest, rejects_bad_record_markers) {
    const std::string good = encode(plain_grid(4, 3));
    std::string bad = good;
    overwrite_u32(bad, 36, 31);  // record 1 trailing length
    expect_io_error("bad_trailer.gri", bad, "record 1: bad record marker");

    bad = good;
    overwrite_u32(bad, 0, 40);  // record 1 leading length
    expect_io_error("bad_leader.gri", bad, "record 1: bad record marker");

    bad = good;
    overwrite_u32(bad, kData, 0xffffffffu);  // data record with a negative length
    expect_io_error("negative_length.gri", bad, "record 4:");

    bad = good;
    overwrite_u32(bad, kData + 4 + 16, 12);  // first data record trailer != leader
    expect_io_error("bad_data_trailer.gri", bad, "record 4: bad record marker");

    // A text file is not a grid.
    expect_io_error("text.gri", "-996 3 10.0 20.0\n1000 1030 2000 2040\n", "record 1:");
}

TEST(IrapTest, rejects_truncated_files) {
    const std::string good = encode(plain_grid(4, 3));
    expect_io_error("empty.gri", "", "record 1: truncated");
    expect_io_error("header_only.gri", good.substr(0, 40), "record 2: truncated");
    // Cut in the middle of the second data record (record 5).
    expect_io_error("cut_data.gri", good.substr(0, kData + 24 + 10), "record 5: truncated");
    // Cut exactly after the first data record: the values end early.
    expect_io_error("cut_between.gri", good.substr(0, kData + 24),
                    "record 5: truncated: the data end after 4 of 12 values");
}

TEST(IrapTest, rejects_absurd_sizes) {
    Grid g = plain_grid(4, 3);
    std::string bytes = encode(g);
    overwrite_u32(bytes, kRec2, 100000);      // nx
    overwrite_u32(bytes, kRec1 + 4, 100000);  // ny: 1e10 nodes in a 200-byte file
    expect_io_error("huge.gri", bytes, "record 2:");

    bytes = encode(g);
    overwrite_u32(bytes, kRec2, 0x7fffffffu);
    expect_io_error("huge_nx.gri", bytes, "record 2:");

    // Below the index limit but far more than the file holds: nothing is allocated for it, and
    // the data run out at the first missing record.
    bytes = encode(g);
    overwrite_u32(bytes, kRec2, 40000);
    overwrite_u32(bytes, kRec1 + 4, 40000);
    expect_io_error("absurd.gri", bytes,
                    "record 7: truncated: the data end after 12 of 1600000000");

    bytes = encode(g);
    overwrite_u32(bytes, kRec2, static_cast<std::uint32_t>(-4));
    expect_io_error("negative_nx.gri", bytes, "record 2: nx = -4");

    bytes = encode(g);
    overwrite_u32(bytes, kRec1 + 4, 0);
    expect_io_error("zero_ny.gri", bytes, "record 1: ny = 0");
}

TEST(IrapTest, rejects_wrong_id) {
    Grid g = plain_grid(4, 3);
    g.id = -997;
    expect_io_error("wrong_id.gri", encode(g), "record 1: wrong id -997");
}

TEST(IrapTest, rejects_bad_increments_and_rotation) {
    Grid g = plain_grid(4, 3);
    g.xinc = std::numeric_limits<float>::quiet_NaN();
    expect_io_error("nan_xinc.gri", encode(g), "record 1: increments");
    g = plain_grid(4, 3);
    g.yinc = std::numeric_limits<float>::infinity();
    expect_io_error("inf_yinc.gri", encode(g), "record 1: increments");
    g = plain_grid(4, 3);
    g.xinc = 0.0f;
    expect_io_error("zero_xinc.gri", encode(g), "record 1: increments");
    g = plain_grid(4, 3);
    g.rotation_deg = std::numeric_limits<float>::quiet_NaN();
    expect_io_error("nan_rotation.gri", encode(g), "record 2: non-finite rotation");
    g = plain_grid(4, 3);
    g.xori = std::numeric_limits<float>::quiet_NaN();
    expect_io_error("nan_origin.gri", encode(g), "record 1: non-finite origin");
}

TEST(IrapTest, rejects_wrong_value_counts) {
    Grid g = plain_grid(4, 3);
    g.values.resize(11);  // complete records, one value short
    expect_io_error("too_few.gri", encode(g), "record 7: truncated: the data end after 11 of 12");

    g = plain_grid(4, 3);
    g.values.push_back(1.0f);  // a 13th value in a fourth data record
    expect_io_error("extra_record.gri", encode(g), "record 7: 12 bytes follow");

    g = plain_grid(4, 3);
    g.values.push_back(1.0f);
    g.per_record = 5;  // records of 5, 5, 3: the last one overruns the 12 nodes
    expect_io_error("too_many.gri", encode(g), "record 6: too many values");

    g = plain_grid(4, 3);
    std::string bytes = encode(g);
    bytes += "junk";
    expect_io_error("trailing.gri", bytes, "record 7: 4 bytes follow");

    // A data record that is not a whole number of floats.
    g = plain_grid(4, 3);
    bytes = encode(g);
    std::string odd;
    put_record(odd, "abcdefg");
    bytes.insert(kData, odd);
    expect_io_error("odd_record.gri", bytes, "record 4: data record of 7 bytes");
}

TEST(IrapTest, rejects_grids_with_nothing_to_triangulate) {
    Grid g = plain_grid(3, 3);
    std::fill(g.values.begin(), g.values.end(), kUndef);
    g.values[0] = 1500.0f;
    g.values[8] = 1500.0f;
    expect_io_error("all_undefined.gri", encode(g), "nothing to triangulate");
    expect_io_error("one_row.gri", encode(plain_grid(5, 1)), "nothing to triangulate");
}

}  // namespace
}  // namespace geomesh

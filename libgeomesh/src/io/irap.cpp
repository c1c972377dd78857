// Irap/ROXAR binary horizon grids (.gri), as RMS and xtgeo write them.
//
// The file is a sequence of big-endian Fortran sequential records, each framed by its byte
// length (int32) before and after. The header layout was checked against xtgeo's reader
// (equinor/xtgeo src/xtgeo/cxtgeo/clib/src/surf_import_irap_bin.c) and the Drogon and Reek files
// of xtgeo-testdata:
//     record 1 (32 bytes): int32 id (-996), int32 ny, float32 xori, xmax, yori, ymax, xinc, yinc
//     record 2 (16 bytes): int32 nx, float32 rotation [deg, anticlockwise from the x axis],
//                          float32 x0ori, y0ori (rotation origin; xtgeo ignores it, RMS writes
//                          xori, yori again)
//     record 3 (28 bytes): 7 int32, unused
//     records 4..: float32 values, i (columns, nx) fastest, then j, split over any number of
//                  records (RMS writes one record per row).
// xmax and ymax are the unrotated extent, xori + (nx - 1) * xinc; like xtgeo we derive node
// positions from the origin, the increments and the rotation only (surf_xyz_from_ij.c):
//     x = xori + i * xinc * cos(rot) - j * yinc * sin(rot)
//     y = yori + i * xinc * sin(rot) + j * yinc * cos(rot)
// A negative yinc (xtgeo's yflip = -1) needs no special case in this form.
//
// Values are depths (positive down). They are kept as read, and the model is flagged
// z_positive_down, as the GOCAD reader does for ZPOSITIVE Depth.
//
// Undefined nodes: Irap's documented marker is 9999900.0, but RMS writes 1e30 in binary grids
// (Reek's 71,003 undefined nodes are 1e30; xtgeo treats anything above 0.99e30 as undefined).
// Every value >= 9999900 and every non-finite value is undefined. Undefined nodes are left out:
// a cell with four defined corners gives two triangles, one with exactly three gives one.

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <istream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "geomesh/core/error.h"
#include "geomesh/io/io.h"

namespace geomesh {

namespace {

constexpr std::int32_t kIrapId = -996;
constexpr float kUndefinedLimit = 9999900.0f;  // Irap's undefined value; 1e30 is above it too
constexpr std::size_t kHeaderRecords = 3;

std::string format_double(double v) {
    std::ostringstream ss;
    ss.precision(std::numeric_limits<float>::max_digits10);
    ss << v;
    return ss.str();
}

// Big-endian reader over the whole file with Fortran record framing. Every failure names the
// file and the (1-based) record.
class RecordReader {
public:
    RecordReader(std::string data, std::string source)
        : data_(std::move(data)), source_(std::move(source)) {}

    struct Record {
        std::size_t offset = 0;  // first payload byte
        std::size_t length = 0;  // payload bytes
    };

    bool at_end() const { return pos_ == data_.size(); }
    std::size_t remaining() const { return data_.size() - pos_; }
    std::size_t records_read() const { return record_no_; }

    // Next record; its leading and trailing lengths must agree and lie inside the file.
    Record next() {
        ++record_no_;
        if (remaining() < 4) {
            fail(at_end() ? "truncated: the file ends where this record should start"
                          : "truncated: the file ends inside the record's leading length");
        }
        const std::int32_t length = int32_at(pos_);
        if (length < 0) {
            fail("bad record marker: leading length " + std::to_string(length) + " is negative");
        }
        const auto n = static_cast<std::size_t>(length);
        if (remaining() - 4 < n) {
            fail("truncated: the record announces " + std::to_string(n) + " bytes but only " +
                 std::to_string(remaining() - 4) + " follow");
        }
        if (remaining() - 4 - n < 4) {
            fail("truncated: the file ends before the record's trailing length");
        }
        const std::int32_t trailing = int32_at(pos_ + 4 + n);
        if (trailing != length) {
            fail("bad record marker: leading length " + std::to_string(length) +
                 " does not match trailing length " + std::to_string(trailing));
        }
        Record r{pos_ + 4, n};
        pos_ += n + 8;
        return r;
    }

    // Next record, which must have exactly `expected` payload bytes (the header records).
    Record next_sized(std::size_t expected, const char* what) {
        const Record r = next();
        if (r.length != expected) {
            fail(std::string("bad record marker: the ") + what + " record has " +
                 std::to_string(r.length) + " bytes, expected " + std::to_string(expected) +
                 " (not an Irap binary grid?)");
        }
        return r;
    }

    std::int32_t int32_at(std::size_t offset) const {
        return static_cast<std::int32_t>(uint32_at(offset));
    }
    float float_at(std::size_t offset) const { return std::bit_cast<float>(uint32_at(offset)); }

    [[noreturn]] void fail(const std::string& message) const { fail_at(record_no_, message); }
    [[noreturn]] void fail_at(std::size_t record, const std::string& message) const {
        throw IoError(source_ + ":record " + std::to_string(record) + ": " + message);
    }

private:
    std::uint32_t uint32_at(std::size_t offset) const {
        const auto* b = reinterpret_cast<const unsigned char*>(data_.data() + offset);
        return (std::uint32_t{b[0]} << 24) | (std::uint32_t{b[1]} << 16) |
               (std::uint32_t{b[2]} << 8) | std::uint32_t{b[3]};
    }

    std::string data_;
    std::string source_;
    std::size_t pos_ = 0;
    std::size_t record_no_ = 0;
};

std::string read_all(std::istream& in, const std::string& source) {
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) {
        throw IoError(source + ": read error");
    }
    return ss.str();
}

bool is_defined(float v) { return std::isfinite(v) && v < kUndefinedLimit; }

}  // namespace

RawModel parse_irap(std::istream& in, const std::string& source) {
    RecordReader rec(read_all(in, source), source);

    // Record 1: id, ny, xori, xmax, yori, ymax, xinc, yinc.
    const auto r1 = rec.next_sized(32, "first header");
    const std::int32_t id = rec.int32_at(r1.offset);
    if (id != kIrapId) {
        rec.fail("wrong id " + std::to_string(id) + ", expected " + std::to_string(kIrapId) +
                 " (not an Irap binary grid)");
    }
    const std::int32_t ny = rec.int32_at(r1.offset + 4);
    const double xori = rec.float_at(r1.offset + 8);
    const double yori = rec.float_at(r1.offset + 16);
    const double xinc = rec.float_at(r1.offset + 24);
    const double yinc = rec.float_at(r1.offset + 28);
    if (ny <= 0) {
        rec.fail("ny = " + std::to_string(ny) + " nodes; must be positive");
    }
    if (!std::isfinite(xori) || !std::isfinite(yori)) {
        rec.fail("non-finite origin (" + format_double(xori) + ", " + format_double(yori) + ")");
    }
    if (!std::isfinite(xinc) || !std::isfinite(yinc) || xinc == 0.0 || yinc == 0.0) {
        rec.fail("increments xinc = " + format_double(xinc) + ", yinc = " + format_double(yinc) +
                 " must be finite and non-zero");
    }

    // Record 2: nx, rotation, rotation origin (unused).
    const auto r2 = rec.next_sized(16, "second header");
    const std::int32_t nx = rec.int32_at(r2.offset);
    const double rotation_deg = rec.float_at(r2.offset + 4);
    if (nx <= 0) {
        rec.fail("nx = " + std::to_string(nx) + " nodes; must be positive");
    }
    if (!std::isfinite(rotation_deg)) {
        rec.fail("non-finite rotation " + format_double(rotation_deg));
    }

    // Record 3: seven unused integers.
    rec.next_sized(28, "third header");

    // Sizes come from an untrusted header: reserve only what the rest of the file can hold
    // (4 bytes a value); a header announcing more is caught as truncation at the record where
    // the data run out.
    const std::uint64_t n_nodes = static_cast<std::uint64_t>(nx) * static_cast<std::uint64_t>(ny);
    if (n_nodes > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) {
        rec.fail_at(2, "a grid of " + std::to_string(nx) + " x " + std::to_string(ny) + " = " +
                           std::to_string(n_nodes) + " nodes is too large");
    }
    const std::uint64_t available = rec.remaining() / 4;
    std::vector<float> values;
    values.reserve(static_cast<std::size_t>(std::min(n_nodes, available)));
    while (values.size() < n_nodes) {
        if (rec.at_end()) {
            rec.fail_at(rec.records_read() + 1,
                        "truncated: the data end after " + std::to_string(values.size()) + " of " +
                            std::to_string(n_nodes) + " values" +
                            (n_nodes > available
                                 ? " (the " + std::to_string(nx) + " x " + std::to_string(ny) +
                                       " grid of the header needs more than the "
                                       "whole file holds)"
                                 : std::string()));
        }
        const auto r = rec.next();
        if (r.length % 4 != 0) {
            rec.fail("data record of " + std::to_string(r.length) +
                     " bytes is not a whole number of float32 values");
        }
        const std::size_t n = r.length / 4;
        if (n > n_nodes - values.size()) {
            rec.fail("too many values: the grid has " + std::to_string(n_nodes) + " nodes, " +
                     std::to_string(values.size()) + " read before this record of " +
                     std::to_string(n));
        }
        for (std::size_t k = 0; k < n; ++k) {
            values.push_back(rec.float_at(r.offset + 4 * k));
        }
    }
    if (!rec.at_end()) {
        rec.fail_at(rec.records_read() + 1, std::to_string(rec.remaining()) + " bytes follow the " +
                                                std::to_string(n_nodes) + " values of the " +
                                                std::to_string(nx) + " x " + std::to_string(ny) +
                                                " grid");
    }

    RawModel raw;
    raw.source = source;
    raw.indexed_nodes = true;
    raw.meta.z_positive_down = true;  // Irap grids store depth (or time), positive down
    const std::string stem = source.empty() || source == "-"
                                 ? std::string()
                                 : std::filesystem::path(source).stem().string();
    raw.meta.name = stem;

    // Points: the defined nodes only, in node order.
    const double rot = rotation_deg * std::numbers::pi / 180.0;
    const double c = std::cos(rot);
    const double s = std::sin(rot);
    const auto node = [nx](std::int32_t i, std::int32_t j) {
        return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) +
               static_cast<std::size_t>(i);
    };
    std::vector<int> point_of(values.size(), -1);
    std::size_t n_defined = 0;
    for (float v : values) {
        n_defined += is_defined(v) ? 1 : 0;
    }
    raw.points.reserve(n_defined);
    for (std::int32_t j = 0; j < ny; ++j) {
        for (std::int32_t i = 0; i < nx; ++i) {
            const float v = values[node(i, j)];
            if (!is_defined(v)) {
                continue;
            }
            const double di = i * xinc;
            const double dj = j * yinc;
            point_of[node(i, j)] = static_cast<int>(raw.points.size());
            raw.points.emplace_back(xori + di * c - dj * s, yori + di * s + dj * c,
                                    static_cast<double>(v));
        }
    }

    // Triangles. Corners of cell (i, j) in anticlockwise (i, j) order: a b c d. A full cell is
    // split along its shorter diagonal in 3-D; the a-c diagonal wins unless b-d is shorter by more
    // than rounding, so flat grids get one uniform pattern whatever the rotation.
    RawSurface surf;
    surf.name = stem.empty() ? "horizon" : stem;
    surf.kind = SurfaceKind::horizon;
    surf.info["irap_ncol"] = std::to_string(nx);
    surf.info["irap_nrow"] = std::to_string(ny);
    surf.info["irap_xori"] = format_double(xori);
    surf.info["irap_yori"] = format_double(yori);
    surf.info["irap_xinc"] = format_double(xinc);
    surf.info["irap_yinc"] = format_double(yinc);
    surf.info["irap_rotation_deg"] = format_double(rotation_deg);
    // (i, j) anticlockwise maps to anticlockwise in map view unless the axes are mirrored.
    const bool mirrored = (xinc < 0.0) != (yinc < 0.0);
    const auto add = [&](int p, int q, int r) {
        surf.triangles.push_back(mirrored ? std::array<int, 3>{p, r, q}
                                          : std::array<int, 3>{p, q, r});
    };
    const auto dist2 = [&](int p, int q) {
        return (raw.points[static_cast<std::size_t>(p)] - raw.points[static_cast<std::size_t>(q)])
            .sqrnorm();
    };
    for (std::int32_t j = 0; j + 1 < ny; ++j) {
        for (std::int32_t i = 0; i + 1 < nx; ++i) {
            const std::array<int, 4> q = {point_of[node(i, j)], point_of[node(i + 1, j)],
                                          point_of[node(i + 1, j + 1)], point_of[node(i, j + 1)]};
            const int n_def =
                static_cast<int>(std::count_if(q.begin(), q.end(), [](int p) { return p >= 0; }));
            if (n_def == 4) {
                if (dist2(q[1], q[3]) < dist2(q[0], q[2]) * (1.0 - 1e-9)) {
                    add(q[0], q[1], q[3]);
                    add(q[1], q[2], q[3]);
                } else {
                    add(q[0], q[1], q[2]);
                    add(q[0], q[2], q[3]);
                }
            } else if (n_def == 3) {
                std::array<int, 3> t{};
                std::size_t k = 0;
                for (int p : q) {
                    if (p >= 0) {
                        t[k++] = p;
                    }
                }
                add(t[0], t[1], t[2]);
            }
        }
    }
    if (surf.triangles.empty()) {
        throw IoError(source + ": no cell of the " + std::to_string(nx) + " x " +
                      std::to_string(ny) + " grid has three defined corners (" +
                      std::to_string(n_defined) + " defined nodes): nothing to triangulate");
    }
    surf.triangle_patch.assign(surf.triangles.size(), 0);
    raw.patches.push_back(RawPatch{});
    raw.surfaces.push_back(std::move(surf));

    // Drop defined nodes that no triangle uses (isolated nodes), so points are what is used.
    std::vector<int> used(raw.points.size(), 0);
    for (const auto& t : raw.surfaces.front().triangles) {
        for (int p : t) {
            used[static_cast<std::size_t>(p)] = 1;
        }
    }
    if (std::find(used.begin(), used.end(), 0) != used.end()) {
        std::vector<int> remap(raw.points.size(), -1);
        std::vector<Vec3> kept;
        for (std::size_t p = 0; p < raw.points.size(); ++p) {
            if (used[p]) {
                remap[p] = static_cast<int>(kept.size());
                kept.push_back(raw.points[p]);
            }
        }
        raw.points = std::move(kept);
        for (auto& t : raw.surfaces.front().triangles) {
            for (int& p : t) {
                p = remap[static_cast<std::size_t>(p)];
            }
        }
    }
    return raw;
}

}  // namespace geomesh

// Cube headers (GOCAD Voxet, JSON sidecar) and their values, streamed in slabs. See cube.h.
//
// Every size comes from a header the user may have got wrong, so it is checked against the
// files before anything is allocated from it: the values a header declares must fit in the
// property file from its offset, and a cube must be read in slabs when it would not fit in
// memory as doubles.

#include "geomesh/io/cube.h"

#include <segyio/segy.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "geomesh/core/error.h"
#include "text_reader.h"

namespace geomesh {

namespace {

namespace fs = std::filesystem;

// Largest cell count accepted from a header at all (2^40, about 1.1e12): beyond it the products
// below could overflow, and no file on this kind of machine holds that many.
constexpr std::uint64_t kMaxCells = std::uint64_t(1) << 40;

std::string resolve(const std::string& header, const std::string& file) {
    const fs::path p(file);
    if (p.is_absolute()) return p.string();
    return (fs::path(header).parent_path() / p).lexically_normal().string();
}

std::uint64_t checked_cells(const std::array<std::int64_t, 3>& d, const std::string& where) {
    for (int a = 0; a < 3; ++a) {
        if (d[static_cast<std::size_t>(a)] < 1) {
            throw InvalidInput(where + ": dimension " + std::to_string(a) + " is " +
                               std::to_string(d[static_cast<std::size_t>(a)]) + " (must be >= 1)");
        }
    }
    std::uint64_t n = 1;
    for (std::int64_t v : d) {
        if (static_cast<std::uint64_t>(v) > kMaxCells ||
            n > kMaxCells / static_cast<std::uint64_t>(v))
            throw InvalidInput(where + ": " + std::to_string(d[0]) + " x " + std::to_string(d[1]) +
                               " x " + std::to_string(d[2]) + " cells are more than any cube " +
                               "geomesh reads (2^40)");
        n *= static_cast<std::uint64_t>(v);
    }
    return n;
}

// The numbers of a text cube (whitespace-separated, in the file's order). \throws IoError
// naming the line of a token that is not a number, or InvalidInput when there are not `cells`.
std::vector<double> read_text_values(const CubeHeader& h,
                                     const CubeProperty& p,
                                     std::uint64_t cells) {
    std::ifstream in(p.file, std::ios::binary);
    if (!in) throw IoError(p.file + ": cannot open");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<double> out;
    out.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(cells, text.size() / 2 + 1)));
    std::size_t line = 1;
    const char* c = text.c_str();
    const char* end = c + text.size();
    while (c < end) {
        if (*c == '\n') ++line;
        if (std::isspace(static_cast<unsigned char>(*c))) {
            ++c;
            continue;
        }
        char* stop = nullptr;
        const double v = std::strtod(c, &stop);
        if (stop == c || (stop < end && !std::isspace(static_cast<unsigned char>(*stop)))) {
            const char* e = c;
            while (e < end && !std::isspace(static_cast<unsigned char>(*e)) && e - c < 40) ++e;
            throw IoError(p.file + ":" + std::to_string(line) + ": '" + std::string(c, e) +
                          "' is not a number");
        }
        out.push_back(v);
        c = stop;
    }
    if (out.size() != cells) {
        throw InvalidInput(h.source + ": property '" + p.name + "': the header declares " +
                           std::to_string(h.dims[0]) + " x " + std::to_string(h.dims[1]) + " x " +
                           std::to_string(h.dims[2]) + " = " + std::to_string(cells) +
                           " values but " + p.file + " holds " + std::to_string(out.size()) +
                           " numbers");
    }
    return out;
}

// Every property file exists and holds the declared values.
void check_files(const CubeHeader& h) {
    const std::uint64_t cells = checked_cells(h.dims, h.source);
    if (h.properties.empty()) throw InvalidInput(h.source + ": the cube has no property");
    std::set<std::string> names;
    for (const CubeProperty& p : h.properties) {
        if (!names.insert(p.name).second) {
            throw InvalidInput(h.source + ": property '" + p.name + "' is declared twice");
        }
        std::error_code ec;
        const auto size = fs::file_size(p.file, ec);
        if (ec) {
            throw IoError(h.source + ": property '" + p.name + "': cannot read its file " + p.file +
                          " (" + ec.message() + ")");
        }
        if (p.dtype == CubeDtype::text) {
            if (p.offset != 0 || p.column_gap != 0) {
                throw InvalidInput(h.source + ": property '" + p.name +
                                   "': a text cube has no byte offset");
            }
            (void)read_text_values(h, p, cells);
            continue;
        }
        const std::uint64_t columns = cells / static_cast<std::uint64_t>(h.dims[2]);
        const std::uint64_t need = p.offset +
                                   cells * static_cast<std::uint64_t>(dtype_size(p.dtype)) +
                                   (columns - 1) * p.column_gap;
        if (size < need) {
            throw InvalidInput(h.source + ": property '" + p.name + "': the header declares " +
                               std::to_string(h.dims[0]) + " x " + std::to_string(h.dims[1]) +
                               " x " + std::to_string(h.dims[2]) + " = " + std::to_string(cells) +
                               " values of " + std::to_string(dtype_size(p.dtype)) + " bytes (" +
                               std::to_string(need) + " bytes with the offset " +
                               std::to_string(p.offset) + ") but " + p.file + " has " +
                               std::to_string(size) + " bytes: truncated, or the header is wrong");
        }
        if (h.format == "raw" && size != need) {
            throw InvalidInput(h.source + ": property '" + p.name + "': the sidecar declares " +
                               std::to_string(need) + " bytes but " + p.file + " has " +
                               std::to_string(size) +
                               ": dims, dtype or offset disagree with the file");
        }
    }
}

// -- GOCAD Voxet ------------------------------------------------------------------------------

CubeHeader read_voxet(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path + ": cannot open");
    detail::LineReader r(in, path);
    CubeHeader h;
    h.source = path;
    h.format = "voxet";
    Vec3 o(0.0), u(0.0), v(0.0), w(0.0), lo(0.0), hi(1.0);
    bool have_n = false, have_o = false;
    std::map<long long, CubeProperty> props;
    std::map<long long, std::string> etype;
    std::map<long long, long long> esize;
    std::string line;
    bool first = true;
    auto vec3 = [&](const std::vector<std::string_view>& t, const char* what) {
        if (t.size() < 4) r.fail(std::string(what) + " needs three numbers");
        return Vec3(detail::parse_double(t[1], r, what), detail::parse_double(t[2], r, what),
                    detail::parse_double(t[3], r, what));
    };
    auto prop = [&](const std::vector<std::string_view>& t) -> CubeProperty& {
        if (t.size() < 3) r.fail(std::string(t[0]) + " needs a property number and a value");
        return props[detail::parse_int(t[1], r, "property number", 1, 1 << 20)];
    };
    while (r.next(line)) {
        const auto t = detail::split(line);
        if (t.empty()) continue;
        if (first) {
            if (!detail::starts_with_ci(line, "GOCAD Voxet")) {
                r.fail("not a GOCAD Voxet header (it must start with 'GOCAD Voxet')");
            }
            first = false;
            continue;
        }
        const std::string key = detail::to_upper(t[0]);
        if (key == "AXIS_O") {
            o = vec3(t, "AXIS_O");
            have_o = true;
        } else if (key == "AXIS_U") {
            u = vec3(t, "AXIS_U");
        } else if (key == "AXIS_V") {
            v = vec3(t, "AXIS_V");
        } else if (key == "AXIS_W") {
            w = vec3(t, "AXIS_W");
        } else if (key == "AXIS_MIN") {
            lo = vec3(t, "AXIS_MIN");
        } else if (key == "AXIS_MAX") {
            hi = vec3(t, "AXIS_MAX");
        } else if (key == "AXIS_N") {
            if (t.size() < 4) r.fail("AXIS_N needs three counts");
            for (int a = 0; a < 3; ++a) {
                h.dims[static_cast<std::size_t>(a)] = detail::parse_int(
                    t[static_cast<std::size_t>(a) + 1], r, "AXIS_N", 1, 1LL << 40);
            }
            have_n = true;
        } else if (key == "ZPOSITIVE") {
            h.z_positive_down = t.size() > 1 && detail::to_upper(t[1]) == "DEPTH";
        } else if (key == "PROPERTY") {
            CubeProperty& p = prop(t);
            p.name = std::string(t[2]);
        } else if (key == "PROP_FILE") {
            // The file name may contain spaces: everything after the number.
            CubeProperty& p = prop(t);
            const auto from = static_cast<std::size_t>(t[2].data() - line.data());
            p.file = resolve(path, std::string(detail::trim(std::string_view(line).substr(from))));
        } else if (key == "PROP_OFFSET") {
            // prop(t) first: it checks that t[2] exists (the right side of an assignment is
            // evaluated before the left).
            CubeProperty& p = prop(t);
            p.offset =
                static_cast<std::uint64_t>(detail::parse_int(t[2], r, "PROP_OFFSET", 0, 1LL << 50));
        } else if (key == "PROP_NO_DATA_VALUE") {
            CubeProperty& p = prop(t);
            p.no_data = detail::parse_double(t[2], r, "PROP_NO_DATA_VALUE");
        } else if (key == "PROP_ESIZE") {
            prop(t);
            esize[detail::parse_int(t[1], r, "property number")] =
                detail::parse_int(t[2], r, "PROP_ESIZE", 1, 8);
        } else if (key == "PROP_ETYPE") {
            prop(t);
            etype[detail::parse_int(t[1], r, "property number")] = detail::to_upper(t[2]);
        } else if (key == "PROP_FORMAT") {
            if (t.size() > 2 && detail::to_upper(t[2]) != "RAW") {
                r.fail("PROP_FORMAT " + std::string(t[2]) + " is not supported (only RAW)");
            }
        }
    }
    if (first) throw IoError(path + ": empty file");
    if (!have_n || !have_o) throw IoError(path + ": AXIS_N and AXIS_O are required");
    // Nodes are the cell centres, evenly between AXIS_MIN and AXIS_MAX along each axis vector.
    const std::array<Vec3, 3> axes = {u, v, w};
    Vec3 origin = o;
    for (std::size_t a = 0; a < 3; ++a) {
        const double span = hi[static_cast<int>(a)] - lo[static_cast<int>(a)];
        origin += lo[static_cast<int>(a)] * axes[a];
        const std::int64_t n = h.dims[a];
        h.step[a] = n > 1 ? (span / static_cast<double>(n - 1)) * axes[a] : span * axes[a];
        if (h.step[a].norm() == 0.0) {
            throw InvalidInput(path + ": axis " + std::string(1, "UVW"[a]) +
                               " has zero length: the cells would be flat");
        }
    }
    h.origin = origin;
    for (auto& [id, p] : props) {
        if (p.name.empty()) p.name = "property_" + std::to_string(id);
        if (p.file.empty())
            throw InvalidInput(path + ": property '" + p.name + "' has no PROP_FILE");
        const long long size = esize.count(id) ? esize[id] : 4;
        const std::string type = etype.count(id) ? etype[id] : "IEEE";
        // GOCAD writes its raw property files big-endian.
        p.big_endian = true;
        if (type == "IEEE" && size == 4) {
            p.dtype = CubeDtype::float32;
        } else if (type == "IEEE" && size == 8) {
            p.dtype = CubeDtype::float64;
        } else if ((type == "INTEGER" || type == "INT" || type == "OCTET") && size == 1) {
            p.dtype = CubeDtype::uint8;
        } else if ((type == "INTEGER" || type == "INT" || type == "SHORT") && size == 2) {
            p.dtype = CubeDtype::int16;
        } else if ((type == "INTEGER" || type == "INT") && size == 4) {
            p.dtype = CubeDtype::int32;
        } else {
            throw InvalidInput(path + ": property '" + p.name + "': PROP_ETYPE " + type +
                               " with PROP_ESIZE " + std::to_string(size) + " is not supported");
        }
        h.properties.push_back(p);
    }
    check_files(h);
    return h;
}

// -- JSON sidecar -----------------------------------------------------------------------------

CubeHeader read_sidecar(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw IoError(path + ": cannot open");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
        throw IoError(path + ": not valid JSON (" + e.what() + ")");
    }
    if (!j.is_object()) throw IoError(path + ": the sidecar must be a JSON object");
    static const std::set<std::string> kKeys = {"dims",   "origin",    "spacing",    "dtype",
                                                "endian", "order",     "z_positive", "no_data",
                                                "offset", "properties"};
    for (auto it = j.begin(); it != j.end(); ++it) {
        if (!kKeys.count(it.key())) {
            throw InvalidInput(path + ": unknown key '" + it.key() + "' (known: dims, origin, " +
                               "spacing, dtype, endian, order, z_positive, no_data, offset, " +
                               "properties)");
        }
    }
    auto need = [&](const char* key) -> const nlohmann::json& {
        if (!j.contains(key)) throw InvalidInput(path + ": key '" + key + "' is required");
        return j[key];
    };
    auto triple = [&](const char* key) {
        const nlohmann::json& a = need(key);
        if (!a.is_array() || a.size() != 3) {
            throw InvalidInput(path + ": '" + key + "' must be an array of three numbers");
        }
        std::array<double, 3> out{};
        for (std::size_t i = 0; i < 3; ++i) {
            if (!a[i].is_number() || !std::isfinite(a[i].get<double>())) {
                throw InvalidInput(path + ": '" + key + "' must be an array of three numbers");
            }
            out[i] = a[i].get<double>();
        }
        return out;
    };
    auto text = [&](const char* key, const std::string& fallback) {
        if (!j.contains(key)) return fallback;
        if (!j[key].is_string()) throw InvalidInput(path + ": '" + key + "' must be a string");
        return j[key].get<std::string>();
    };
    CubeHeader h;
    h.source = path;
    h.format = "raw";
    const auto dims = triple("dims");
    for (std::size_t a = 0; a < 3; ++a) {
        if (dims[a] != std::floor(dims[a]) || dims[a] < 1 || dims[a] > 1e12) {
            throw InvalidInput(path + ": 'dims' must be three positive integers");
        }
        h.dims[a] = static_cast<std::int64_t>(dims[a]);
    }
    const auto origin = triple("origin"), spacing = triple("spacing");
    h.origin = Vec3(origin[0], origin[1], origin[2]);
    for (std::size_t a = 0; a < 3; ++a) {
        if (!(spacing[a] > 0.0)) throw InvalidInput(path + ": 'spacing' must be positive");
        Vec3 s(0.0);
        s[static_cast<int>(a)] = spacing[a];
        h.step[a] = s;
    }
    const std::string order = text("order", "x-fastest");
    if (order != "x-fastest" && order != "z-fastest") {
        throw InvalidInput(path + ": 'order' is '" + order + "' (x-fastest or z-fastest)");
    }
    h.u_fastest = order == "x-fastest";
    const std::string zpos = text("z_positive", "up");
    if (zpos != "up" && zpos != "down") {
        throw InvalidInput(path + ": 'z_positive' is '" + zpos + "' (up or down)");
    }
    h.z_positive_down = zpos == "down";
    const std::string endian = text("endian", "little");
    if (endian != "little" && endian != "big") {
        throw InvalidInput(path + ": 'endian' is '" + endian + "' (little or big)");
    }
    CubeDtype dtype;
    try {
        dtype = parse_cube_dtype(text("dtype", "float32"));
    } catch (const InvalidInput& e) {
        throw InvalidInput(path + ": " + e.what());
    }
    std::optional<double> no_data;
    if (j.contains("no_data")) {
        if (!j["no_data"].is_number()) throw InvalidInput(path + ": 'no_data' must be a number");
        no_data = j["no_data"].get<double>();
    }
    std::uint64_t offset = 0;
    if (j.contains("offset")) {
        if (!j["offset"].is_number_unsigned()) {
            throw InvalidInput(path + ": 'offset' must be a non-negative integer");
        }
        offset = j["offset"].get<std::uint64_t>();
    }
    const nlohmann::json& props = need("properties");
    if (!props.is_object() || props.empty()) {
        throw InvalidInput(path + ": 'properties' must map property names to files");
    }
    for (auto it = props.begin(); it != props.end(); ++it) {
        if (!it.value().is_string()) {
            throw InvalidInput(path + ": property '" + it.key() + "' must name a file");
        }
        CubeProperty p;
        p.name = it.key();
        p.file = resolve(path, it.value().get<std::string>());
        p.offset = offset;
        p.dtype = dtype;
        p.big_endian = endian == "big";
        p.no_data = no_data;
        h.properties.push_back(p);
    }
    check_files(h);
    return h;
}

// -- SEG-Y ------------------------------------------------------------------------------------

// segyio (Debian's libsegyio) parses the headers; the values are then streamed by
// read_cube_slabs like any w-fastest cube, the trace headers skipped as column gaps.
struct SegyFile {
    segy_file* fp = nullptr;
    explicit SegyFile(const std::string& path) : fp(segy_open(path.c_str(), "rb")) {}
    ~SegyFile() {
        if (fp) segy_close(fp);
    }
    SegyFile(const SegyFile&) = delete;
    SegyFile& operator=(const SegyFile&) = delete;
};

CubeHeader read_segy(const std::string& path, double z_scale) {
    if (!(z_scale > 0.0) || !std::isfinite(z_scale)) {
        throw InvalidInput("z_scale must be > 0");
    }
    SegyFile f(path);
    if (!f.fp) throw IoError(path + ": cannot open");
    std::vector<char> bin(static_cast<std::size_t>(segy_binheader_size()));
    if (segy_binheader(f.fp, bin.data()) != SEGY_OK) {
        throw InvalidInput(path + ": no SEG-Y binary header (the file is shorter than 3600 bytes)");
    }
    const int samples = segy_samples(bin.data());
    const int format = segy_format(bin.data());
    CubeDtype dtype;
    switch (format) {
        case SEGY_IBM_FLOAT_4_BYTE:
            dtype = CubeDtype::ibm32;
            break;
        case SEGY_SIGNED_INTEGER_4_BYTE:
            dtype = CubeDtype::int32;
            break;
        case SEGY_SIGNED_SHORT_2_BYTE:
            dtype = CubeDtype::int16;
            break;
        case SEGY_IEEE_FLOAT_4_BYTE:
            dtype = CubeDtype::float32;
            break;
        case SEGY_SIGNED_CHAR_1_BYTE:
            dtype = CubeDtype::int8;
            break;
        default:
            throw InvalidInput(path + ": data sample format " + std::to_string(format) +
                               " (binary header byte 3225) is not supported (1, 2, 3, 5, 8)");
    }
    if (samples <= 0 || samples > 1000000) {
        throw InvalidInput(path + ": " + std::to_string(samples) +
                           " samples per trace (binary header byte 3221)");
    }
    const long trace0 = segy_trace0(bin.data());
    const int trace_bsize = segy_trsize(format, samples);
    std::error_code ec;
    const std::uint64_t size = fs::file_size(path, ec);
    const std::uint64_t trace_bytes = 240 + static_cast<std::uint64_t>(trace_bsize);
    if (ec || trace0 < 3600 || size <= static_cast<std::uint64_t>(trace0) ||
        (size - static_cast<std::uint64_t>(trace0)) % trace_bytes != 0) {
        throw InvalidInput(path + ": " + std::to_string(size) + " bytes are not the headers plus " +
                           "whole traces of " + std::to_string(samples) + " samples of " +
                           std::to_string(dtype_size(dtype)) +
                           " bytes (truncated, or not a SEG-Y file)");
    }
    int count = 0;
    if (segy_traces(f.fp, &count, trace0, trace_bsize) != SEGY_OK || count < 1) {
        throw InvalidInput(path + ": cannot count the traces");
    }
    const auto traces = static_cast<std::uint64_t>(count);
    struct Trace {
        std::int32_t il, xl;
        double x, y, delay;
    };
    std::vector<Trace> tr(static_cast<std::size_t>(traces));
    std::vector<char> th(SEGY_TRACE_HEADER_SIZE);
    for (int t = 0; t < count; ++t) {
        if (segy_traceheader(f.fp, t, th.data(), trace0, trace_bsize) != SEGY_OK) {
            throw IoError(path + ": cannot read trace header " + std::to_string(t + 1));
        }
        std::int32_t il = 0, xl = 0, x = 0, y = 0, scalar = 0, delay = 0;
        segy_get_field(th.data(), SEGY_TR_INLINE, &il);
        segy_get_field(th.data(), SEGY_TR_CROSSLINE, &xl);
        segy_get_field(th.data(), SEGY_TR_CDP_X, &x);
        segy_get_field(th.data(), SEGY_TR_CDP_Y, &y);
        segy_get_field(th.data(), SEGY_TR_SOURCE_GROUP_SCALAR, &scalar);
        segy_get_field(th.data(), SEGY_TR_DELAY_REC_TIME, &delay);
        const double scale = scalar == 0 ? 1.0 : (scalar > 0 ? scalar : -1.0 / scalar);
        tr[static_cast<std::size_t>(t)] = {il, xl, x * scale, y * scale,
                                           static_cast<double>(delay)};
    }
    // The sample interval in microseconds (binary header, else the first trace header).
    float dt_us = 0.0f;
    if (segy_sample_interval(f.fp, 1000.0f, &dt_us) != SEGY_OK || !(dt_us > 0.0f)) {
        dt_us = 1000.0f;
    }
    std::vector<std::int32_t> ils, xls;
    for (const Trace& t : tr) {
        ils.push_back(t.il);
        xls.push_back(t.xl);
    }
    std::sort(ils.begin(), ils.end());
    ils.erase(std::unique(ils.begin(), ils.end()), ils.end());
    std::sort(xls.begin(), xls.end());
    xls.erase(std::unique(xls.begin(), xls.end()), xls.end());
    const std::uint64_t nil = ils.size(), nxl = xls.size();
    if (nil * nxl != traces) {
        throw InvalidInput(path + ": " + std::to_string(traces) + " traces on " +
                           std::to_string(nil) + " inlines x " + std::to_string(nxl) +
                           " crosslines (bytes 189, 193): not a regular post-stack cube");
    }
    // Inline sorting: crosslines fastest (columns along v); crossline sorting: inlines fastest.
    const bool v_columns = nxl == 1 || tr[0].il == tr[1].il;
    auto at = [&](std::uint64_t i, std::uint64_t j) -> const Trace& {
        return tr[static_cast<std::size_t>(v_columns ? i * nxl + j : j * nil + i)];
    };
    for (std::uint64_t i = 0; i < nil; ++i) {
        for (std::uint64_t j = 0; j < nxl; ++j) {
            const Trace& t = at(i, j);
            if (t.il != ils[i] || t.xl != xls[j]) {
                throw InvalidInput(path + ": trace " +
                                   std::to_string(v_columns ? i * nxl + j + 1 : j * nil + i + 1) +
                                   " is inline " + std::to_string(t.il) + ", crossline " +
                                   std::to_string(t.xl) + ": the traces are not sorted by " +
                                   "inline or by crossline");
            }
        }
    }
    CubeHeader h;
    h.source = path;
    h.format = "segy";
    h.dims = {static_cast<std::int64_t>(nil), static_cast<std::int64_t>(nxl), samples};
    h.u_fastest = false;
    h.v_columns = v_columns;
    h.z_positive_down = true;
    const double dz = dt_us / 1000.0 * z_scale;
    const Trace& o = at(0, 0);
    h.origin = Vec3(o.x, o.y, o.delay * z_scale);
    // Steps from the far ends of the lines: CDP X/Y are often rounded to whole units, which
    // the neighbouring traces would carry over the whole survey.
    auto step = [&](const Trace& end, std::uint64_t n) {
        return n > 1 ? Vec3((end.x - o.x) / static_cast<double>(n - 1),
                            (end.y - o.y) / static_cast<double>(n - 1), 0.0)
                     : Vec3(0.0);
    };
    h.step[0] = step(at(nil - 1, 0), nil);
    h.step[1] = step(at(0, nxl - 1), nxl);
    h.step[2] = Vec3(0.0, 0.0, dz);
    // A single line: the cells across it are as wide as along it.
    if (nil == 1) h.step[0] = Vec3(-h.step[1][1], h.step[1][0], 0.0);
    if (nxl == 1) h.step[1] = Vec3(-h.step[0][1], h.step[0][0], 0.0);
    if (h.step[0].norm() == 0.0 || h.step[1].norm() == 0.0) {
        throw InvalidInput(path + ": the CDP X/Y of the traces (bytes 181, 185) do not move " +
                           "between inlines or crosslines: no geometry");
    }
    CubeProperty p;
    p.name = "amplitude";
    p.file = path;
    p.offset = static_cast<std::uint64_t>(trace0) + 240;
    p.column_gap = 240;
    p.dtype = dtype;
    p.big_endian = true;
    h.properties.push_back(p);
    check_files(h);
    return h;
}

// -- values -----------------------------------------------------------------------------------

template <class T>
double load(const unsigned char* b, bool swap) {
    T v;
    unsigned char tmp[sizeof(T)];
    std::memcpy(tmp, b, sizeof(T));
    if (swap) std::reverse(tmp, tmp + sizeof(T));
    std::memcpy(&v, tmp, sizeof(T));
    return static_cast<double>(v);
}

// Converts n stored values to doubles.
void convert(const unsigned char* in, std::size_t n, const CubeProperty& p, double* out) {
    const bool swap = p.big_endian != (std::endian::native == std::endian::big);
    const std::size_t sz = static_cast<std::size_t>(dtype_size(p.dtype));
    for (std::size_t i = 0; i < n; ++i, in += sz) {
        switch (p.dtype) {
            case CubeDtype::uint8:
                out[i] = *in;
                break;
            case CubeDtype::int8:
                out[i] = static_cast<signed char>(*in);
                break;
            case CubeDtype::uint16:
                out[i] = load<std::uint16_t>(in, swap);
                break;
            case CubeDtype::int16:
                out[i] = load<std::int16_t>(in, swap);
                break;
            case CubeDtype::uint32:
                out[i] = load<std::uint32_t>(in, swap);
                break;
            case CubeDtype::int32:
                out[i] = load<std::int32_t>(in, swap);
                break;
            case CubeDtype::float32:
                out[i] = load<float>(in, swap);
                break;
            case CubeDtype::float64:
                out[i] = load<double>(in, swap);
                break;
            case CubeDtype::ibm32: {
                // IBM System/360: sign, excess-64 exponent of 16, 24-bit fraction; big-endian.
                const std::uint32_t u = (std::uint32_t(in[0]) << 24) |
                                        (std::uint32_t(in[1]) << 16) | (std::uint32_t(in[2]) << 8) |
                                        std::uint32_t(in[3]);
                const double frac = static_cast<double>(u & 0xffffffu);
                const int exp16 = static_cast<int>((u >> 24) & 0x7fu) - 64;
                out[i] = ((u >> 31) ? -1.0 : 1.0) * std::ldexp(frac, 4 * exp16 - 24);
                break;
            }
            case CubeDtype::text: {
                out[i] = std::numeric_limits<double>::quiet_NaN();  // read apart
                break;
            }
        }
    }
}

}  // namespace

CubeDtype parse_cube_dtype(const std::string& name) {
    static const std::map<std::string, CubeDtype> kNames = {
        {"uint8", CubeDtype::uint8},     {"int8", CubeDtype::int8},
        {"uint16", CubeDtype::uint16},   {"int16", CubeDtype::int16},
        {"uint32", CubeDtype::uint32},   {"int32", CubeDtype::int32},
        {"float32", CubeDtype::float32}, {"float64", CubeDtype::float64},
        {"ibm32", CubeDtype::ibm32},     {"text", CubeDtype::text}};
    auto it = kNames.find(name);
    if (it == kNames.end()) {
        throw InvalidInput(
            "unknown dtype '" + name +
            "' (uint8, int8, uint16, int16, uint32, int32, float32, float64, ibm32, text)");
    }
    return it->second;
}

const char* to_string(CubeDtype dtype) {
    switch (dtype) {
        case CubeDtype::uint8:
            return "uint8";
        case CubeDtype::int8:
            return "int8";
        case CubeDtype::uint16:
            return "uint16";
        case CubeDtype::int16:
            return "int16";
        case CubeDtype::uint32:
            return "uint32";
        case CubeDtype::int32:
            return "int32";
        case CubeDtype::float32:
            return "float32";
        case CubeDtype::float64:
            return "float64";
        case CubeDtype::ibm32:
            return "ibm32";
        case CubeDtype::text:
            return "text";
    }
    return "?";
}

int dtype_size(CubeDtype dtype) {
    switch (dtype) {
        case CubeDtype::uint8:
        case CubeDtype::int8:
            return 1;
        case CubeDtype::uint16:
        case CubeDtype::int16:
            return 2;
        case CubeDtype::uint32:
        case CubeDtype::int32:
        case CubeDtype::float32:
        case CubeDtype::ibm32:
            return 4;
        case CubeDtype::float64:
            return 8;
        case CubeDtype::text:
            return 0;
    }
    return 1;
}

std::uint64_t CubeHeader::cells() const {
    return static_cast<std::uint64_t>(dims[0]) * static_cast<std::uint64_t>(dims[1]) *
           static_cast<std::uint64_t>(dims[2]);
}

Vec3 CubeHeader::centre(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return origin + static_cast<double>(i) * step[0] + static_cast<double>(j) * step[1] +
           static_cast<double>(k) * step[2];
}

const CubeProperty& CubeHeader::property(const std::string& name) const {
    if (name.empty() && properties.size() == 1) return properties[0];
    std::string names;
    for (const CubeProperty& p : properties) {
        if (p.name == name) return p;
        names += (names.empty() ? "" : ", ") + p.name;
    }
    throw InvalidInput(source + ": " +
                       (name.empty() ? std::string("the cube has several properties")
                                     : "no property '" + name + "'") +
                       ": choose one of " + names);
}

CubeHeader read_cube_header(const std::string& path, const CubeHeaderOptions& options) {
    const std::string ext = fs::path(path).extension().string();
    std::string lower(ext);
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (lower == ".vo") return read_voxet(path);
    if (lower == ".json") return read_sidecar(path);
    if (lower == ".sgy" || lower == ".segy") return read_segy(path, options.z_scale);
    throw InvalidInput(path +
                       ": not a cube (a SEG-Y .sgy/.segy, a GOCAD Voxet .vo or a JSON sidecar "
                       ".json)");
}

CubeReadStats read_cube_slabs(const CubeHeader& h,
                              const std::string& name,
                              std::int64_t layers,
                              const CubeSlabFn& slab) {
    const CubeProperty& p = h.property(name);
    const std::uint64_t n_cells = checked_cells(h.dims, h.source);
    std::vector<double> text_values;
    if (p.dtype == CubeDtype::text) text_values = read_text_values(h, p, n_cells);
    std::ifstream in(p.file, std::ios::binary);
    if (!in) throw IoError(p.file + ": cannot open");
    const std::int64_t nu = h.dims[0], nv = h.dims[1], nw = h.dims[2];
    layers = std::clamp<std::int64_t>(layers, 1, nw);
    const std::size_t sz = static_cast<std::size_t>(dtype_size(p.dtype));
    const std::size_t layer = static_cast<std::size_t>(nu * nv);
    std::vector<unsigned char> raw;
    std::vector<double> values;
    CubeReadStats st;
    st.min = std::numeric_limits<double>::infinity();
    st.max = -std::numeric_limits<double>::infinity();
    auto read_at = [&](std::uint64_t pos, unsigned char* dst, std::size_t bytes) {
        in.seekg(static_cast<std::streamoff>(pos));
        in.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(bytes));
        if (!in || static_cast<std::size_t>(in.gcount()) != bytes) {
            throw IoError(p.file + ": cannot read " + std::to_string(bytes) + " bytes at offset " +
                          std::to_string(pos) + " (the file changed or is truncated)");
        }
    };
    for (std::int64_t k0 = 0; k0 < nw; k0 += layers) {
        const std::int64_t nk = std::min(layers, nw - k0);
        const std::size_t n = layer * static_cast<std::size_t>(nk);
        raw.resize(n * sz);
        values.resize(n);
        if (!text_values.empty()) {
            for (std::int64_t k = k0; k < k0 + nk; ++k) {
                for (std::int64_t j = 0; j < nv; ++j) {
                    for (std::int64_t i = 0; i < nu; ++i) {
                        const auto column =
                            static_cast<std::size_t>(h.v_columns ? i * nv + j : j * nu + i);
                        values[static_cast<std::size_t>(i + nu * (j + nv * (k - k0)))] =
                            h.u_fastest
                                ? text_values[static_cast<std::size_t>(i + nu * (j + nv * k))]
                                : text_values[column * static_cast<std::size_t>(nw) +
                                              static_cast<std::size_t>(k)];
                    }
                }
            }
        } else if (h.u_fastest) {
            read_at(p.offset + static_cast<std::uint64_t>(k0) * layer * sz, raw.data(), n * sz);
            convert(raw.data(), n, p, values.data());
        } else {
            // w fastest: each (i, j) column holds the slab's layers in one run.
            std::vector<unsigned char> col(static_cast<std::size_t>(nk) * sz);
            std::vector<double> colv(static_cast<std::size_t>(nk));
            for (std::int64_t i = 0; i < nu; ++i) {
                for (std::int64_t j = 0; j < nv; ++j) {
                    const auto column =
                        static_cast<std::uint64_t>(h.v_columns ? i * nv + j : j * nu + i);
                    const std::uint64_t at =
                        p.offset + column * (static_cast<std::uint64_t>(nw) * sz + p.column_gap) +
                        static_cast<std::uint64_t>(k0) * sz;
                    read_at(at, col.data(), col.size());
                    convert(col.data(), colv.size(), p, colv.data());
                    for (std::int64_t k = 0; k < nk; ++k) {
                        values[static_cast<std::size_t>(i + nu * (j + nv * k))] =
                            colv[static_cast<std::size_t>(k)];
                    }
                }
            }
        }
        for (double& v : values) {
            ++st.values;
            if (std::isnan(v)) {
                ++st.nan;
            } else if (p.no_data && v == *p.no_data) {
                ++st.no_data;
                v = std::numeric_limits<double>::quiet_NaN();
            } else {
                st.min = std::min(st.min, v);
                st.max = std::max(st.max, v);
            }
        }
        slab(k0, nk, values);
    }
    if (st.values == st.nan + st.no_data) st.min = st.max = 0.0;
    return st;
}

std::vector<double> read_cube_values(const CubeHeader& h,
                                     const std::string& name,
                                     CubeReadStats* stats,
                                     std::uint64_t max_bytes) {
    const std::uint64_t cells = checked_cells(h.dims, h.source);
    if (cells > max_bytes / sizeof(double)) {
        throw InvalidInput(h.source + ": " + std::to_string(cells) + " cells take " +
                           std::to_string(cells * sizeof(double) >> 20) +
                           " MiB as doubles, more than the " + std::to_string(max_bytes >> 20) +
                           " MiB allowed: read the cube in slabs");
    }
    std::vector<double> out(static_cast<std::size_t>(cells));
    const std::size_t layer = static_cast<std::size_t>(h.dims[0] * h.dims[1]);
    const CubeReadStats st = read_cube_slabs(
        h, name, 64, [&](std::int64_t k0, std::int64_t, const std::vector<double>& v) {
            std::copy(
                v.begin(), v.end(),
                out.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(k0) * layer));
        });
    if (stats) *stats = st;
    return out;
}

}  // namespace geomesh

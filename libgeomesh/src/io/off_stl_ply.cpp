// .off (one surface), .stl (ASCII solids as surfaces, or binary) and .ply (ASCII or binary
// little/big endian; a `surface_id` face property keeps surfaces apart).

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>
#include <thread>

#include "format_util.h"
#include "geomesh/core/error.h"
#include "geomesh/io/io.h"
#include "text_reader.h"

namespace geomesh {

namespace {

std::string slurp(std::istream& in, const std::string& source) {
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) {
        throw IoError(source + ": read error");
    }
    return ss.str();
}

// Whitespace token stream over text with line numbers, for formats without line structure.
class Tokens {
public:
    Tokens(std::istream& in, std::string source) : r_(in, std::move(source)) {}
    bool next(std::string_view& tok) {
        while (pos_ >= toks_.size()) {
            if (!r_.next(line_)) {
                return false;
            }
            std::string_view l = line_;
            const std::size_t hash = l.find('#');
            if (hash != std::string_view::npos) {
                l = l.substr(0, hash);
            }
            toks_ = detail::split(l);
            pos_ = 0;
        }
        tok = toks_[pos_++];
        return true;
    }
    std::string_view need(const char* what) {
        std::string_view t;
        if (!next(t)) {
            r_.fail(std::string("unexpected end of file: expected ") + what);
        }
        return t;
    }
    const detail::LineReader& reader() const { return r_; }

private:
    detail::LineReader r_;
    std::string line_;
    std::vector<std::string_view> toks_;
    std::size_t pos_ = 0;
};

void put_point(std::string& buf, const Vec3& p) { detail::append_point(buf, p); }

}  // namespace

RawModel parse_off(std::istream& in, const std::string& source) {
    RawModel raw;
    raw.source = source;
    Tokens t(in, source);
    std::string_view head = t.need("OFF header");
    if (head != "OFF") {
        t.reader().fail("not an OFF file (first token '" + std::string(head) + "')");
    }
    const long long nv = detail::parse_int(t.need("vertex count"), t.reader(), "vertex count", 0);
    const long long nf = detail::parse_int(t.need("face count"), t.reader(), "face count", 0);
    detail::parse_int(t.need("edge count"), t.reader(), "edge count", 0);
    raw.points.reserve(detail::reserve_hint(nv));
    for (long long i = 0; i < nv; ++i) {
        Vec3 p;
        for (int k = 0; k < 3; ++k) {
            p[k] = detail::parse_double(t.need("vertex coordinate"), t.reader(), "coordinate");
        }
        raw.points.push_back(p);
    }
    RawSurface s;
    s.name = "surface";
    for (long long i = 0; i < nf; ++i) {
        const long long n =
            detail::parse_int(t.need("face size"), t.reader(), "face size", 3, 1000);
        std::vector<int> idx;
        for (long long k = 0; k < n; ++k) {
            idx.push_back(static_cast<int>(
                detail::parse_int(t.need("vertex index"), t.reader(), "vertex index", 0, nv - 1)));
        }
        for (std::size_t k = 1; k + 1 < idx.size(); ++k) {
            s.triangles.push_back({idx[0], idx[k], idx[k + 1]});
            s.triangle_line.push_back(t.reader().line_no());
        }
    }
    raw.surfaces.push_back(std::move(s));
    return raw;
}

void write_off(const Model& model, std::ostream& out) {
    const NodeNumbering nodes = number_nodes(model);
    std::string buf = "OFF\n" + std::to_string(nodes.points.size()) + " " +
                      std::to_string(model.face_count()) + " 0\n";
    for (const Vec3& p : nodes.points) {
        put_point(buf, p);
        buf += '\n';
    }
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        for (auto f : s.mesh.faces()) {
            buf += '3';
            for (auto v : s.mesh.fv_range(f)) {
                buf += ' ' + std::to_string(nodes.index(model, static_cast<int>(si), v));
            }
            buf += '\n';
        }
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

RawModel parse_stl(std::istream& in, const std::string& source) {
    RawModel raw;
    raw.source = source;
    raw.indexed_nodes = false;  // STL is a soup: every corner repeats its point
    const std::string data = slurp(in, source);
    const bool ascii_start = data.size() >= 5 && detail::starts_with_ci(data, "solid") &&
                             data.find("facet", 0) != std::string::npos;
    if (!ascii_start) {
        if (data.size() < 84) {
            throw IoError(source + ": binary STL shorter than its 84-byte header");
        }
        std::uint32_t n = 0;
        std::memcpy(&n, data.data() + 80, 4);
        if constexpr (std::endian::native == std::endian::big) {
            n = __builtin_bswap32(n);
        }
        const std::uint64_t expected = 84 + 50ull * n;
        if (expected != data.size()) {
            throw IoError(source + ": binary STL header announces " + std::to_string(n) +
                          " triangles (" + std::to_string(expected) + " bytes) but the file has " +
                          std::to_string(data.size()) + " bytes");
        }
        RawSurface s;
        s.name = "surface";
        raw.points.reserve(3ull * n);
        for (std::uint32_t t = 0; t < n; ++t) {
            const char* rec = data.data() + 84 + 50ull * t;
            std::array<int, 3> tri{};
            for (int k = 0; k < 3; ++k) {
                float c[3];
                std::memcpy(c, rec + 12 + 12 * k, 12);
                Vec3 p(c[0], c[1], c[2]);
                if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
                    throw IoError(source + ": triangle " + std::to_string(t + 1) +
                                  " has a non-finite coordinate");
                }
                tri[static_cast<std::size_t>(k)] = static_cast<int>(raw.points.size());
                raw.points.push_back(p);
            }
            s.triangles.push_back(tri);
        }
        raw.surfaces.push_back(std::move(s));
        return raw;
    }
    std::istringstream text(data);
    detail::LineReader r(text, source);
    std::string line;
    RawSurface* cur = nullptr;
    std::array<int, 3> tri{};
    int corner = -1;
    while (r.next(line)) {
        auto tok = detail::split(line);
        if (tok.empty()) {
            continue;
        }
        const std::string key = detail::to_upper(tok[0]);
        if (key == "SOLID") {
            if (cur) {
                r.fail("'solid' inside another solid");
            }
            RawSurface s;
            for (std::size_t k = 1; k < tok.size(); ++k) {
                s.name += (k > 1 ? " " : "") + std::string(tok[k]);
            }
            if (s.name.empty()) s.name = "surface";
            raw.surfaces.push_back(std::move(s));
            cur = &raw.surfaces.back();
        } else if (key == "ENDSOLID") {
            if (!cur) r.fail("'endsolid' without 'solid'");
            if (corner >= 0) r.fail("'endsolid' inside a facet's loop");
            cur = nullptr;
        } else if (key == "OUTER") {
            if (!cur) r.fail("'outer loop' outside a solid");
            corner = 0;
        } else if (key == "VERTEX") {
            if (corner < 0 || corner > 2 || tok.size() != 4) {
                r.fail("a facet needs exactly 3 'vertex x y z' lines");
            }
            tri[static_cast<std::size_t>(corner++)] = static_cast<int>(raw.points.size());
            raw.points.emplace_back(detail::parse_double(tok[1], r, "x"),
                                    detail::parse_double(tok[2], r, "y"),
                                    detail::parse_double(tok[3], r, "z"));
        } else if (key == "ENDLOOP") {
            if (!cur) r.fail("'endloop' outside a solid");
            if (corner != 3) r.fail("a facet needs exactly 3 vertices");
            cur->triangles.push_back(tri);
            cur->triangle_line.push_back(r.line_no());
            corner = -1;
        } else if (key == "FACET" || key == "ENDFACET") {
        } else {
            r.fail("unknown STL keyword '" + std::string(tok[0]) + "'");
        }
    }
    if (cur) {
        r.fail("file ends inside solid '" + cur->name + "' (no endsolid)");
    }
    return raw;
}

void write_stl(const Model& model, std::ostream& out, bool binary) {
    auto normal = [](const Vec3& a, const Vec3& b, const Vec3& c) {
        Vec3 n = OpenMesh::cross(b - a, c - a);
        const double l = n.norm();
        return l > 0 ? n / l : n;
    };
    if (binary) {
        char header[80] = {};
        std::string h = "geomesh binary STL " + model.meta.name;
        std::memcpy(header, h.data(), std::min<std::size_t>(h.size(), 79));
        out.write(header, 80);
        std::uint32_t n = static_cast<std::uint32_t>(model.face_count());
        out.write(reinterpret_cast<const char*>(&n), 4);
        for (const Surface& s : model.surfaces) {
            for (auto f : s.mesh.faces()) {
                std::array<Vec3, 3> p;
                int k = 0;
                for (auto v : s.mesh.fv_range(f))
                    p[static_cast<std::size_t>(k++)] = s.mesh.point(v);
                float rec[12];
                Vec3 nn = normal(p[0], p[1], p[2]);
                for (int i = 0; i < 3; ++i) rec[i] = static_cast<float>(nn[i]);
                for (int c = 0; c < 3; ++c)
                    for (int i = 0; i < 3; ++i)
                        rec[3 + 3 * c + i] = static_cast<float>(p[static_cast<std::size_t>(c)][i]);
                out.write(reinterpret_cast<const char*>(rec), 48);
                const std::uint16_t attr = static_cast<std::uint16_t>(s.id & 0xffff);
                out.write(reinterpret_cast<const char*>(&attr), 2);
            }
        }
        return;
    }
    std::string buf;
    for (const Surface& s : model.surfaces) {
        buf += "solid " + s.name + "\n";
        for (auto f : s.mesh.faces()) {
            std::array<Vec3, 3> p;
            int k = 0;
            for (auto v : s.mesh.fv_range(f)) p[static_cast<std::size_t>(k++)] = s.mesh.point(v);
            buf += "facet normal ";
            put_point(buf, normal(p[0], p[1], p[2]));
            buf += "\nouter loop\n";
            for (const Vec3& q : p) {
                buf += "vertex ";
                put_point(buf, q);
                buf += '\n';
            }
            buf += "endloop\nendfacet\n";
        }
        buf += "endsolid " + s.name + "\n";
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

namespace {

enum class PlyType { i8, u8, i16, u16, i32, u32, f32, f64 };

PlyType ply_type(std::string_view t, const detail::LineReader& r) {
    static const std::map<std::string, PlyType> kTypes = {
        {"char", PlyType::i8},    {"int8", PlyType::i8},     {"uchar", PlyType::u8},
        {"uint8", PlyType::u8},   {"short", PlyType::i16},   {"int16", PlyType::i16},
        {"ushort", PlyType::u16}, {"uint16", PlyType::u16},  {"int", PlyType::i32},
        {"int32", PlyType::i32},  {"uint", PlyType::u32},    {"uint32", PlyType::u32},
        {"float", PlyType::f32},  {"float32", PlyType::f32}, {"double", PlyType::f64},
        {"float64", PlyType::f64}};
    auto it = kTypes.find(std::string(t));
    if (it == kTypes.end()) {
        r.fail("unknown PLY type '" + std::string(t) + "'");
    }
    return it->second;
}

std::size_t ply_size(PlyType t) {
    switch (t) {
        case PlyType::i8:
        case PlyType::u8:
            return 1;
        case PlyType::i16:
        case PlyType::u16:
            return 2;
        case PlyType::i32:
        case PlyType::u32:
        case PlyType::f32:
            return 4;
        case PlyType::f64:
            return 8;
    }
    return 0;
}

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::f64;
    bool is_list = false;
    PlyType count_type = PlyType::u8;
};

struct PlyElement {
    std::string name;
    long long count = 0;
    std::vector<PlyProperty> props;
};

}  // namespace

RawModel parse_ply(std::istream& in, const std::string& source) {
    RawModel raw;
    raw.source = source;
    const std::string data = slurp(in, source);
    std::istringstream hs(data);
    detail::LineReader r(hs, source);
    std::string line;
    if (!r.next(line) || line != "ply") {
        throw IoError(source + ":1: not a PLY file (no 'ply' magic line)");
    }
    enum class Enc { ascii, le, be } enc = Enc::ascii;
    std::vector<PlyElement> elements;
    bool ended = false;
    while (r.next(line)) {
        auto tok = detail::split(line);
        if (tok.empty()) continue;
        if (tok[0] == "format") {
            if (tok.size() < 2) r.fail("bad format line");
            if (tok[1] == "ascii")
                enc = Enc::ascii;
            else if (tok[1] == "binary_little_endian")
                enc = Enc::le;
            else if (tok[1] == "binary_big_endian")
                enc = Enc::be;
            else
                r.fail("unknown PLY format '" + std::string(tok[1]) + "'");
        } else if (tok[0] == "element") {
            if (tok.size() != 3) r.fail("bad element line");
            elements.push_back(
                PlyElement{std::string(tok[1]),
                           detail::parse_int(tok[2], r, "element count", 0, 1LL << 40),
                           {}});
        } else if (tok[0] == "property") {
            if (elements.empty()) r.fail("property before any element");
            PlyProperty p;
            if (tok.size() == 5 && tok[1] == "list") {
                p.is_list = true;
                p.count_type = ply_type(tok[2], r);
                p.type = ply_type(tok[3], r);
                p.name = tok[4];
            } else if (tok.size() == 3) {
                p.type = ply_type(tok[1], r);
                p.name = tok[2];
            } else {
                r.fail("bad property line");
            }
            elements.back().props.push_back(p);
        } else if (tok[0] == "end_header") {
            ended = true;
            break;
        } else if (tok[0] == "comment" || tok[0] == "obj_info") {
        } else {
            r.fail("unknown PLY header line '" + std::string(tok[0]) + "'");
        }
    }
    if (!ended) {
        r.fail("PLY header without end_header");
    }
    std::size_t pos = static_cast<std::size_t>(hs.tellg());
    if (hs.tellg() < 0) pos = data.size();
    // Value readers.
    std::istringstream body(enc == Enc::ascii ? data.substr(pos) : std::string());
    Tokens ascii(body, source);
    auto read_value = [&](PlyType t) -> double {
        if (enc == Enc::ascii) {
            std::string_view tok = ascii.need("PLY value");
            return detail::parse_double(tok, ascii.reader(), "PLY value");
        }
        const std::size_t n = ply_size(t);
        if (pos + n > data.size()) {
            throw IoError(source + ": PLY data ends early (truncated file)");
        }
        unsigned char b[8];
        std::memcpy(b, data.data() + pos, n);
        pos += n;
        const bool swap = (enc == Enc::be) != (std::endian::native == std::endian::big);
        if (swap) std::reverse(b, b + n);
        switch (t) {
            case PlyType::i8: {
                std::int8_t v;
                std::memcpy(&v, b, 1);
                return v;
            }
            case PlyType::u8:
                return b[0];
            case PlyType::i16: {
                std::int16_t v;
                std::memcpy(&v, b, 2);
                return v;
            }
            case PlyType::u16: {
                std::uint16_t v;
                std::memcpy(&v, b, 2);
                return v;
            }
            case PlyType::i32: {
                std::int32_t v;
                std::memcpy(&v, b, 4);
                return v;
            }
            case PlyType::u32: {
                std::uint32_t v;
                std::memcpy(&v, b, 4);
                return v;
            }
            case PlyType::f32: {
                float v;
                std::memcpy(&v, b, 4);
                return v;
            }
            case PlyType::f64: {
                double v;
                std::memcpy(&v, b, 8);
                return v;
            }
        }
        return 0.0;
    };
    std::map<int, int> surface_of_id;
    for (const PlyElement& el : elements) {
        if (enc != Enc::ascii) {
            // Each element needs at least one byte per property: refuse counts the file cannot
            // hold.
            std::size_t min_bytes = 0;
            for (const PlyProperty& p : el.props)
                min_bytes += p.is_list ? ply_size(p.count_type) : ply_size(p.type);
            if (min_bytes &&
                static_cast<unsigned long long>(el.count) > (data.size() - pos) / min_bytes + 1) {
                throw IoError(source + ": PLY header announces " + std::to_string(el.count) + " " +
                              el.name + " elements, more than the file holds");
            }
        }
        for (long long i = 0; i < el.count; ++i) {
            Vec3 p(0.0);
            std::vector<int> idx;
            int sid = 0;
            for (const PlyProperty& pr : el.props) {
                if (pr.is_list) {
                    const double n = read_value(pr.count_type);
                    if (n < 0 || n > 1000) throw IoError(source + ": bad PLY list length");
                    for (int k = 0; k < static_cast<int>(n); ++k) {
                        const double v = read_value(pr.type);
                        if (el.name == "face" &&
                            (pr.name == "vertex_indices" || pr.name == "vertex_index")) {
                            if (!(v >= 0 && v < static_cast<double>(raw.points.size()))) {
                                throw IoError(source + ": face " + std::to_string(i + 1) +
                                              ": vertex index " + detail::fmt(v) + " out of range");
                            }
                            idx.push_back(static_cast<int>(v));
                        }
                    }
                } else {
                    const double v = read_value(pr.type);
                    if (el.name == "vertex") {
                        if (!std::isfinite(v))
                            throw IoError(source + ": vertex " + std::to_string(i + 1) +
                                          ": non-finite value");
                        if (pr.name == "x") p[0] = v;
                        if (pr.name == "y") p[1] = v;
                        if (pr.name == "z") p[2] = v;
                    } else if (el.name == "face" && pr.name == "surface_id") {
                        if (!(v >= -2147483648.0 && v <= 2147483647.0) || v != std::floor(v)) {
                            throw IoError(source + ": face " + std::to_string(i + 1) +
                                          ": surface_id " + detail::fmt(v) +
                                          " is not a whole number in the int range");
                        }
                        sid = static_cast<int>(v);
                    }
                }
            }
            if (el.name == "vertex") {
                raw.points.push_back(p);
            } else if (el.name == "face") {
                if (idx.size() < 3)
                    throw IoError(source + ": face " + std::to_string(i + 1) +
                                  " has fewer than 3 vertices");
                auto [it, inserted] =
                    surface_of_id.try_emplace(sid, static_cast<int>(raw.surfaces.size()));
                if (inserted) {
                    RawSurface s;
                    s.id = sid;
                    s.name = "surface_" + std::to_string(sid);
                    raw.surfaces.push_back(std::move(s));
                }
                RawSurface& s = raw.surfaces[static_cast<std::size_t>(it->second)];
                for (std::size_t k = 1; k + 1 < idx.size(); ++k) {
                    s.triangles.push_back({idx[0], idx[k], idx[k + 1]});
                }
            }
        }
    }
    return raw;
}

void write_ply(const Model& model, std::ostream& out, bool binary) {
    const NodeNumbering nodes = number_nodes(model);
    std::string buf = "ply\nformat ";
    buf += binary ? "binary_little_endian 1.0\n" : "ascii 1.0\n";
    buf += "comment geomesh model " + model.meta.name + "\n";
    buf += "element vertex " + std::to_string(nodes.points.size()) +
           "\nproperty double x\nproperty double y\nproperty double z\n";
    buf += "element face " + std::to_string(model.face_count()) +
           "\nproperty list uchar int vertex_indices\nproperty int surface_id\nend_header\n";
    auto put = [&](const auto& v) {
        auto le = v;
        if constexpr (std::endian::native == std::endian::big) {
            unsigned char* b = reinterpret_cast<unsigned char*>(&le);
            std::reverse(b, b + sizeof(le));
        }
        buf.append(reinterpret_cast<const char*>(&le), sizeof(le));
    };
    // Written in pieces of about 16 MB: a model of millions of faces is not held twice.
    auto flush = [&](bool always) {
        if (always || buf.size() >= (std::size_t(16) << 20)) {
            out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
            buf.clear();
        }
    };
    for (const Vec3& p : nodes.points) {
        if (binary) {
            put(p[0]);
            put(p[1]);
            put(p[2]);
        } else {
            put_point(buf, p);
            buf += '\n';
        }
        flush(false);
    }
    if (binary && model.face_count() >= (std::size_t(1) << 20)) {
        // Millions of faces: each surface's records made apart, two surfaces at once, written
        // in order.
        flush(true);
        std::vector<std::string> part(model.surfaces.size());
        std::atomic<std::size_t> next{0};
        auto work = [&]() {
            for (std::size_t si; (si = next++) < model.surfaces.size();) {
                const Surface& s = model.surfaces[si];
                std::string& b = part[si];
                b.reserve(s.mesh.n_faces() * 17);
                for (auto f : s.mesh.faces()) {
                    char rec[17];
                    rec[0] = 3;
                    int k = 0;
                    for (auto v : s.mesh.fv_range(f)) {
                        const auto idx =
                            static_cast<std::int32_t>(nodes.index(model, static_cast<int>(si), v));
                        std::memcpy(rec + 1 + 4 * k++, &idx, 4);
                    }
                    const auto id = static_cast<std::int32_t>(s.id);
                    std::memcpy(rec + 13, &id, 4);
                    if constexpr (std::endian::native == std::endian::big) {
                        for (int q = 0; q < 4; ++q) std::reverse(rec + 1 + 4 * q, rec + 5 + 4 * q);
                    }
                    b.append(rec, 17);
                }
            }
        };
        std::thread other(work);
        work();
        other.join();
        for (const std::string& b : part)
            out.write(b.data(), static_cast<std::streamsize>(b.size()));
        return;
    }
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        for (auto f : s.mesh.faces()) {
            if (binary) {
                put(static_cast<std::uint8_t>(3));
                for (auto v : s.mesh.fv_range(f))
                    put(static_cast<std::int32_t>(nodes.index(model, static_cast<int>(si), v)));
                put(static_cast<std::int32_t>(s.id));
            } else {
                buf += '3';
                for (auto v : s.mesh.fv_range(f))
                    buf += ' ' + std::to_string(nodes.index(model, static_cast<int>(si), v));
                buf += ' ' + std::to_string(s.id) + '\n';
            }
            flush(false);
        }
    }
    flush(true);
}

}  // namespace geomesh

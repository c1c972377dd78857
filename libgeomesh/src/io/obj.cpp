// Wavefront .obj: `o`/`g` groups become surfaces. geomesh writes `g surface_<id>` with the exact
// name, kind, patches and regions in `# geomesh` comments, so round trips are lossless.

#include <map>
#include <sstream>

#include "format_util.h"
#include "geomesh/core/error.h"
#include "geomesh/io/io.h"
#include "text_reader.h"

namespace geomesh {

RawModel parse_obj(std::istream& in, const std::string& source) {
    RawModel raw;
    raw.source = source;
    detail::LineReader r(in, source);
    std::string line;
    int cur = -1;
    int cur_patch = -1;
    std::map<std::string, std::string> pending_meta;
    std::map<int, int> patch_index;  // file patch id -> raw patch
    std::map<std::string, int> by_name;
    bool any = false;
    auto surface = [&](const std::string& group) {
        std::string name = pending_meta.count("name") ? pending_meta["name"] : group;
        auto it = by_name.find(name);
        if (it != by_name.end()) {
            cur = it->second;
        } else {
            RawSurface s;
            s.name = name;
            if (pending_meta.count("kind")) s.kind = surface_kind_from_string(pending_meta["kind"]);
            if (pending_meta.count("id")) {
                try {
                    s.id = std::stoi(pending_meta["id"]);
                } catch (...) {
                    r.fail("bad surface id in geomesh comment");
                }
            }
            cur = static_cast<int>(raw.surfaces.size());
            by_name.emplace(name, cur);
            raw.surfaces.push_back(std::move(s));
        }
        pending_meta.clear();
        cur_patch = -1;
    };
    std::vector<std::string_view> tok;  // reused line after line
    std::vector<int> idx;
    while (r.next(line)) {
        std::string_view l = detail::trim(line);
        if (l.empty()) {
            continue;
        }
        if (l[0] == '#') {
            std::string_view c = detail::trim(l.substr(1));
            if (c.rfind("geomesh surface ", 0) == 0) {
                pending_meta = detail::parse_meta_comment(c.substr(16));
            } else if (c.rfind("geomesh patch ", 0) == 0) {
                auto kv = detail::parse_meta_comment(c.substr(14));
                const int id =
                    static_cast<int>(detail::parse_int(kv["id"], r, "patch id", 0, 1 << 30));
                auto [it, inserted] =
                    patch_index.try_emplace(id, static_cast<int>(raw.patches.size()));
                if (inserted) {
                    raw.patches.push_back(RawPatch{id, kv.count("name") ? kv["name"] : ""});
                }
                cur_patch = it->second;
            } else if (c.rfind("geomesh model ", 0) == 0) {
                detail::apply_model_meta(std::string(c.substr(14)), raw.meta);
            } else if (c.rfind("geomesh region ", 0) == 0) {
                auto kv = detail::parse_meta_comment(c.substr(15));
                Region reg;
                reg.id = static_cast<int>(detail::parse_int(kv["id"], r, "region id", 0, 1 << 30));
                reg.name = kv["name"];
                reg.is_universe = kv["universe"] == "1";
                // sides=f12,b3: patch 12 seen from its front, patch 3 from its back
                const std::string list = kv["sides"];
                for (std::string_view t : detail::split(list, true)) {
                    if (t.size() < 2 || (t[0] != 'f' && t[0] != 'b')) {
                        r.fail("bad region side '" + std::string(t) + "'");
                    }
                    const int pid =
                        static_cast<int>(detail::parse_int(t.substr(1), r, "patch id", 0, 1 << 30));
                    auto it = patch_index.find(pid);
                    if (it == patch_index.end()) {
                        r.fail("region names unknown patch " + std::to_string(pid));
                    }
                    reg.sides.push_back(RegionSide{it->second, t[0] == 'f'});
                }
                raw.regions.push_back(std::move(reg));
            }
            continue;
        }
        detail::split_into(l, tok);
        const std::string_view cmd = tok[0];
        if (cmd == "v") {
            if (tok.size() < 4) {
                r.fail("a vertex needs 3 coordinates");
            }
            raw.points.emplace_back(detail::parse_double(tok[1], r, "x"),
                                    detail::parse_double(tok[2], r, "y"),
                                    detail::parse_double(tok[3], r, "z"));
            any = true;
        } else if (cmd == "f") {
            if (tok.size() < 4) {
                r.fail("a face needs at least 3 vertices");
            }
            if (cur < 0) {
                surface("surface");
            }
            idx.clear();
            for (std::size_t k = 1; k < tok.size(); ++k) {
                std::string_view t = tok[k].substr(0, tok[k].find('/'));
                long long v = detail::parse_int(t, r, "vertex index");
                const long long n = static_cast<long long>(raw.points.size());
                if (v < 0) {
                    v = n + v + 1;  // relative index
                }
                if (v < 1 || v > n) {
                    r.fail("vertex index " + std::string(t) + " out of range [1, " +
                           std::to_string(n) + "]");
                }
                idx.push_back(static_cast<int>(v - 1));
            }
            RawSurface& s = raw.surfaces[static_cast<std::size_t>(cur)];
            for (std::size_t k = 1; k + 1 < idx.size(); ++k) {  // polygons: fan
                s.triangles.push_back({idx[0], idx[k], idx[k + 1]});
                s.triangle_patch.push_back(cur_patch);
                s.triangle_line.push_back(r.line_no());
            }
            any = true;
        } else if (cmd == "o" || cmd == "g") {
            std::string name;
            for (std::size_t k = 1; k < tok.size(); ++k) {
                name += (k > 1 ? " " : "") + std::string(tok[k]);
            }
            surface(name.empty() ? "surface" : name);
        } else if (cmd == "vn" || cmd == "vt" || cmd == "s" || cmd == "usemtl" || cmd == "mtllib" ||
                   cmd == "l" || cmd == "p" || cmd == "vp") {
            // not geometry geomesh keeps
        } else {
            r.fail("unknown OBJ statement '" + std::string(cmd) + "'");
        }
    }
    if (!any) {
        throw IoError(source + ": no vertices or faces: not an OBJ file");
    }
    return raw;
}

void write_obj(const Model& model, std::ostream& out) {
    const NodeNumbering nodes = number_nodes(model);
    std::string buf;
    buf += "# geomesh model " + detail::model_meta_comment(model.meta) + "\n";
    for (const Vec3& p : nodes.points) {
        buf += "v ";
        detail::append_double(buf, p[0]);
        buf += ' ';
        detail::append_double(buf, p[1]);
        buf += ' ';
        detail::append_double(buf, p[2]);
        buf += '\n';
    }
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        buf += "# geomesh surface id=" + std::to_string(s.id) +
               " kind=" + std::string(to_string(s.kind)) + " name=" + s.name + "\n";
        buf += "g surface_" + std::to_string(s.id) + "\n";
        std::map<int, std::vector<FaceHandle>> by_patch;
        for (auto f : s.mesh.faces()) {
            by_patch[s.mesh.property(s.prop.patch, f)].push_back(f);
        }
        for (const auto& [pid, faces] : by_patch) {
            const Patch* p = model.find_patch(pid);
            buf += "# geomesh patch id=" + std::to_string(pid) +
                   (p && !p->name.empty() ? " name=" + p->name : "") + "\n";
            for (FaceHandle f : faces) {
                buf += 'f';
                for (auto v : s.mesh.fv_range(f)) {
                    buf += ' ';
                    buf += std::to_string(nodes.index(model, static_cast<int>(si), v) + 1);
                }
                buf += '\n';
            }
        }
    }
    for (const Region& reg : model.regions) {
        std::string sides;
        for (const RegionSide& side : reg.sides) {
            sides += (sides.empty() ? "" : ",") + std::string(side.front ? "f" : "b") +
                     std::to_string(side.patch);
        }
        buf += "# geomesh region id=" + std::to_string(reg.id) +
               " universe=" + (reg.is_universe ? "1" : "0") + " sides=" + sides +
               " name=" + reg.name + "\n";
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

}  // namespace geomesh

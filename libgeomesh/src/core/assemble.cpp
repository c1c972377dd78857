#include "geomesh/core/assemble.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <tuple>
#include <unordered_map>

#include "geomesh/core/analysis.h"
#include "geomesh/core/error.h"
#include "geomesh/core/predicates.h"

namespace geomesh {

namespace {

std::string where(const RawModel& raw, const RawSurface& s, std::size_t t) {
    std::string text = "surface '" + s.name + "', triangle " + std::to_string(t + 1);
    if (t < s.triangle_line.size() && s.triangle_line[t] != 0) {
        text += " (" + (s.source.empty() ? raw.source : s.source) + ":" +
                std::to_string(s.triangle_line[t]) + ")";
    }
    return text;
}

// Collects repairs of one kind, naming the first few elements.
struct Tally {
    std::string what;
    std::size_t count = 0;
    std::vector<std::string> named = {};
    void add(std::string item, std::size_t max_named) {
        ++count;
        if (named.size() < max_named) {
            named.push_back(std::move(item));
        }
    }
    std::string message() const {
        std::string m = std::to_string(count) + " " + what;
        if (!named.empty()) {
            m += ": ";
            for (std::size_t i = 0; i < named.size(); ++i) {
                m += (i ? "; " : "") + named[i];
            }
            if (count > named.size()) {
                m += "; ...";
            }
        }
        return m;
    }
};

// Canonical index per point: the smallest index among points with identical coordinates.
std::vector<int> weld_points(const std::vector<Vec3>& points, const std::vector<char>& used) {
    std::vector<int> order;
    order.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (used[i]) {
            order.push_back(static_cast<int>(i));
        }
    }
    auto less = [&](int a, int b) {
        const Vec3& p = points[static_cast<std::size_t>(a)];
        const Vec3& q = points[static_cast<std::size_t>(b)];
        return std::tie(p[0], p[1], p[2], a) < std::tie(q[0], q[1], q[2], b);
    };
    std::sort(order.begin(), order.end(), less);
    std::vector<int> canon(points.size(), -1);
    for (std::size_t i = 0; i < order.size();) {
        std::size_t j = i;
        const Vec3& p = points[static_cast<std::size_t>(order[i])];
        while (j < order.size() && points[static_cast<std::size_t>(order[j])] == p) {
            canon[static_cast<std::size_t>(order[j])] = order[i];  // smallest: sorted by index last
            ++j;
        }
        i = j;
    }
    return canon;
}

}  // namespace

constexpr double kMaxCoordinate = 1e12;

Model assemble(RawModel raw, const AssembleOptions& options, AssembleReport* report_out) {
    AssembleReport report;
    const std::size_t n_points = raw.points.size();
    for (std::size_t i = 0; i < n_points; ++i) {
        const Vec3& p = raw.points[i];
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
            throw InvalidInput(raw.source + ": point " + std::to_string(i + 1) +
                               " has a non-finite coordinate");
        }
        // Beyond 1e12 (model units: a million km) a double keeps under a millimetre of
        // resolution per metre, and squared lengths and cross products overflow long before
        // 1e308: such a coordinate is a corrupt file or a wrong unit, not a model.
        for (int k = 0; k < 3; ++k) {
            if (std::abs(p[k]) > kMaxCoordinate) {
                throw InvalidInput(raw.source + ": point " + std::to_string(i + 1) + " has " +
                                   "XYZ"[k] + " = " + std::to_string(p[k]) +
                                   ": coordinates beyond 1e12 are refused (corrupt or wrong unit)");
            }
        }
    }
    std::vector<char> used(n_points, 0);
    for (const RawSurface& s : raw.surfaces) {
        if (!s.triangle_patch.empty() && s.triangle_patch.size() != s.triangles.size()) {
            throw InvariantViolation("reader gave " + std::to_string(s.triangle_patch.size()) +
                                     " patches for " + std::to_string(s.triangles.size()) +
                                     " triangles");
        }
        for (std::size_t t = 0; t < s.triangles.size(); ++t) {
            for (int idx : s.triangles[t]) {
                if (idx < 0 || static_cast<std::size_t>(idx) >= n_points) {
                    throw InvalidInput(where(raw, s, t) + ": vertex index " +
                                       std::to_string(idx + 1) + " out of range [1, " +
                                       std::to_string(n_points) + "]");
                }
                used[static_cast<std::size_t>(idx)] = 1;
            }
            const int patch = s.triangle_patch.empty() ? -1 : s.triangle_patch[t];
            if (patch < -1 || patch >= static_cast<int>(raw.patches.size())) {
                throw InvariantViolation("reader gave patch " + std::to_string(patch));
            }
        }
    }
    report.unused_points = static_cast<std::size_t>(std::count(used.begin(), used.end(), 0));
    {
        // Every triangle on one point: nothing a mesh can be made of.
        const Vec3* first = nullptr;
        bool all_same = true;
        std::size_t count = 0;
        for (std::size_t i = 0; i < n_points && all_same; ++i) {
            if (!used[i]) continue;
            ++count;
            if (!first) first = &raw.points[i];
            all_same = raw.points[i] == *first;
        }
        if (first && all_same && count > 1) {
            throw InvalidInput(raw.source + ": all " + std::to_string(count) +
                               " points of the triangles coincide, at (" +
                               std::to_string((*first)[0]) + ", " + std::to_string((*first)[1]) +
                               ", " + std::to_string((*first)[2]) + ")");
        }
    }

    std::vector<int> canon(n_points);
    if (options.weld) {
        canon = weld_points(raw.points, used);
    } else {
        std::iota(canon.begin(), canon.end(), 0);
    }
    for (std::size_t i = 0; i < n_points; ++i) {
        if (used[i] && canon[i] != static_cast<int>(i)) {
            ++report.welded_vertices;
        }
    }

    // Duplicate nodes: distinct indexed points at one position within one patch of one surface.
    Tally dup{"duplicate nodes merged (coincident nodes within one patch)"};
    // Two raw nodes meet at one canonical point only where welding merged points: none welded,
    // none to look for (most files: skips sorting three corners per triangle).
    if (raw.indexed_nodes && options.weld && report.welded_vertices > 0) {
        std::vector<std::tuple<int, int, int, int>> corners;  // surface, patch, canonical, raw
        for (std::size_t si = 0; si < raw.surfaces.size(); ++si) {
            const RawSurface& s = raw.surfaces[si];
            for (std::size_t t = 0; t < s.triangles.size(); ++t) {
                const int patch = s.triangle_patch.empty() ? -1 : s.triangle_patch[t];
                for (int idx : s.triangles[t]) {
                    corners.emplace_back(static_cast<int>(si), patch,
                                         canon[static_cast<std::size_t>(idx)], idx);
                }
            }
        }
        std::sort(corners.begin(), corners.end());
        corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
        for (std::size_t i = 1; i < corners.size(); ++i) {
            const auto& [s0, p0, c0, r0] = corners[i - 1];
            const auto& [s1, p1, c1, r1] = corners[i];
            if (s0 == s1 && p0 == p1 && c0 == c1) {
                (void)r0;
                dup.add("surface '" + raw.surfaces[static_cast<std::size_t>(s1)].name + "', node " +
                            std::to_string(r1 + 1) + " = node " + std::to_string(c1 + 1),
                        options.max_named);
            }
        }
    }
    report.duplicate_nodes = dup.count;

    Model model;
    model.meta = raw.meta;

    // Patches: keep file ids when they are unique, otherwise number them.
    std::vector<int> patch_id(raw.patches.size(), -1);
    {
        std::set<int> ids;
        bool unique = true;
        for (const RawPatch& p : raw.patches) {
            unique = unique && p.id >= 0 && ids.insert(p.id).second;
        }
        for (std::size_t i = 0; i < raw.patches.size(); ++i) {
            patch_id[i] = unique ? raw.patches[i].id : static_cast<int>(i);
        }
    }
    std::vector<int> patch_surface(raw.patches.size(), -1);
    std::vector<char> patch_flipped(raw.patches.size(), 0);

    // Surface ids: file ids when unique, else numbered in order.
    std::vector<int> surface_id(raw.surfaces.size());
    {
        std::set<int> ids;
        bool unique = true;
        for (const RawSurface& s : raw.surfaces) {
            unique = unique && s.id >= 0 && ids.insert(s.id).second;
        }
        for (std::size_t i = 0; i < raw.surfaces.size(); ++i) {
            surface_id[i] = unique ? raw.surfaces[i].id : static_cast<int>(i);
        }
    }

    Tally degenerate{"degenerate triangles removed (repeated vertex)"};
    Tally duplicate{"duplicate triangles removed"};
    Tally zero_area{"zero-area triangles kept (collinear vertices)"};
    Tally reoriented{"triangles reoriented to agree with their neighbours"};
    Tally split{"vertices kept apart (linked) to stay manifold"};
    Tally empty{"surfaces without triangles dropped"};

    // Node ids follow the order of the points in the file, so that writing what was read
    // reproduces the numbering.
    std::vector<int> node_of_point(n_points, -1);
    {
        int next_node = 0;
        for (std::size_t i = 0; i < n_points; ++i) {
            if (used[i] && canon[i] == static_cast<int>(i)) {
                node_of_point[i] = next_node++;
            }
        }
    }
    std::set<std::string> names;
    int next_default_patch = 0;
    for (int id : patch_id) {
        next_default_patch = std::max(next_default_patch, id + 1);
    }

    // Canonical point -> vertex of the surface being built (-1: none yet).
    std::vector<int> vertex_of(n_points, -1);
    for (std::size_t si = 0; si < raw.surfaces.size(); ++si) {
        RawSurface& rs = raw.surfaces[si];
        std::vector<std::array<int, 3>> tris;
        std::vector<int> tpatch;
        std::vector<std::size_t> tsource;
        // Duplicates: every triangle after the first on the same three nodes (found by sorting
        // the node triples, not by a tree of them: a million triangles read in a fraction of
        // the time).
        std::vector<char> repeated(rs.triangles.size(), 0);
        {
            // (sorted nodes, triangle): 16 bytes a triangle.
            std::vector<std::array<std::uint32_t, 4>> keys;
            keys.reserve(rs.triangles.size());
            for (std::size_t t = 0; t < rs.triangles.size(); ++t) {
                std::array<std::uint32_t, 4> key;
                for (int k = 0; k < 3; ++k) {
                    key[static_cast<std::size_t>(k)] =
                        static_cast<std::uint32_t>(canon[static_cast<std::size_t>(
                            rs.triangles[t][static_cast<std::size_t>(k)])]);
                }
                std::sort(key.begin(), key.begin() + 3);
                key[3] = static_cast<std::uint32_t>(t);
                keys.push_back(key);
            }
            std::sort(keys.begin(), keys.end());
            for (std::size_t i = 1; i < keys.size(); ++i) {
                if (std::equal(keys[i].begin(), keys[i].begin() + 3, keys[i - 1].begin())) {
                    repeated[keys[i][3]] = 1;
                }
            }
        }
        for (std::size_t t = 0; t < rs.triangles.size(); ++t) {
            std::array<int, 3> tri;
            for (int k = 0; k < 3; ++k) {
                tri[static_cast<std::size_t>(k)] =
                    canon[static_cast<std::size_t>(rs.triangles[t][static_cast<std::size_t>(k)])];
            }
            if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
                degenerate.add(where(raw, rs, t), options.max_named);
                continue;
            }
            if (repeated[t]) {
                duplicate.add(where(raw, rs, t), options.max_named);
                continue;
            }
            tris.push_back(tri);
            tpatch.push_back(rs.triangle_patch.empty() ? -1 : rs.triangle_patch[t]);
            tsource.push_back(t);
        }
        if (tris.empty()) {
            empty.add("surface '" + rs.name + "'", options.max_named);
            continue;
        }

        if (options.orient) {
            std::vector<std::array<int, 3>> before = tris;
            orient_triangles(tris);
            // A patch flipped as a whole is structure (GOCAD parts carry their own
            // orientation, and regions name their sides): flip its region sides too. A patch
            // flipped in part had inconsistent triangles: a repair.
            std::map<int, std::pair<std::size_t, std::size_t>> per_patch;  // flipped, total
            for (std::size_t t = 0; t < tris.size(); ++t) {
                auto& [f, n] = per_patch[tpatch[t]];
                ++n;
                if (tris[t] != before[t]) {
                    ++f;
                }
            }
            for (std::size_t t = 0; t < tris.size(); ++t) {
                const auto& [f, n] = per_patch[tpatch[t]];
                if (tris[t] != before[t] && (f != n || tpatch[t] < 0)) {
                    reoriented.add(where(raw, rs, tsource[t]), options.max_named);
                }
            }
            for (const auto& [p, fn] : per_patch) {
                if (p >= 0 && fn.first == fn.second) {
                    patch_flipped[static_cast<std::size_t>(p)] = 1;
                }
            }
        }

        std::string name = rs.name.empty() ? "surface_" + std::to_string(surface_id[si]) : rs.name;
        if (names.count(name)) {
            int k = 2;
            while (names.count(name + "_" + std::to_string(k))) {
                ++k;
            }
            name += "_" + std::to_string(k);
        }
        names.insert(name);
        model.surfaces.emplace_back(surface_id[si], name, rs.kind);
        Surface& surf = model.surfaces.back();
        surf.info = rs.info;

        int default_patch = -1;
        // Room for every vertex and edge without a reallocation (E = V + F - chi: a grid has a
        // few more edges than 1.5 F); reserved memory that is never touched costs no RSS.
        surf.mesh.reserve(tris.size() + 16, 2 * tris.size() + 16, tris.size());
        std::vector<std::pair<VertexHandle, int>> point_of_vertex;
        auto vertex = [&](int c) {
            int& at = vertex_of[static_cast<std::size_t>(c)];
            if (at >= 0) {
                return VertexHandle(at);
            }
            const int node = node_of_point[static_cast<std::size_t>(c)];
            VertexHandle v = surf.add_vertex(raw.points[static_cast<std::size_t>(c)], node);
            at = v.idx();
            point_of_vertex.emplace_back(v, c);
            return v;
        };
        std::vector<std::size_t> failed;
        auto patch_of = [&](std::size_t t) {
            const int p = tpatch[t];
            if (p >= 0) {
                patch_surface[static_cast<std::size_t>(p)] = surf.id;
                return patch_id[static_cast<std::size_t>(p)];
            }
            if (default_patch < 0) {
                default_patch = next_default_patch++;
                model.patches.push_back(Patch{default_patch, surf.id, {}});
            }
            return default_patch;
        };
        for (std::size_t t = 0; t < tris.size(); ++t) {
            const int pid = patch_of(t);
            FaceHandle f =
                surf.add_face(vertex(tris[t][0]), vertex(tris[t][1]), vertex(tris[t][2]), pid);
            if (!f.is_valid()) {
                failed.push_back(t);
            }
        }
        // OpenMesh can refuse a face because of the insertion order: retry once, then give the
        // face its own vertices (same node ids: linked, not cracked).
        std::vector<std::size_t> still_failed;
        for (std::size_t t : failed) {
            FaceHandle f = surf.add_face(vertex(tris[t][0]), vertex(tris[t][1]), vertex(tris[t][2]),
                                         patch_of(t));
            if (!f.is_valid()) {
                still_failed.push_back(t);
            }
        }
        for (std::size_t t : still_failed) {
            std::array<VertexHandle, 3> vs;
            for (int k = 0; k < 3; ++k) {
                const int c = tris[t][static_cast<std::size_t>(k)];
                vs[static_cast<std::size_t>(k)] =
                    surf.add_vertex(raw.points[static_cast<std::size_t>(c)],
                                    node_of_point[static_cast<std::size_t>(c)]);
                point_of_vertex.emplace_back(vs[static_cast<std::size_t>(k)], c);
            }
            FaceHandle f = surf.add_face(vs[0], vs[1], vs[2], patch_of(t));
            GM_CHECK(f.is_valid(), "isolated face refused");
            split.add(where(raw, rs, tsource[t]), options.max_named);
        }

        for (auto f : surf.mesh.faces()) {
            auto it = surf.mesh.cfv_iter(f);
            const Vec3& a = surf.mesh.point(*it);
            const Vec3& b = surf.mesh.point(*++it);
            const Vec3& c = surf.mesh.point(*++it);
            if (collinear(a, b, c)) {
                zero_area.add("surface '" + surf.name + "', face " + std::to_string(f.idx() + 1),
                              options.max_named);
            }
        }

        for (const auto& [v, c] : point_of_vertex) {  // clean for the next surface
            vertex_of[static_cast<std::size_t>(c)] = -1;
        }
        // Per-vertex attributes.
        for (const std::string& attr : rs.attribute_names) {
            auto values = raw.point_attributes.find(attr);
            if (values == raw.point_attributes.end() || values->second.size() != n_points) {
                continue;
            }
            auto h = surf.attribute(attr);
            for (const auto& [v, c] : point_of_vertex) {
                surf.mesh.property(h, v) = values->second[static_cast<std::size_t>(c)];
            }
        }
    }

    for (std::size_t i = 0; i < raw.patches.size(); ++i) {
        if (patch_surface[i] >= 0) {
            model.patches.push_back(Patch{patch_id[i], patch_surface[i], raw.patches[i].name});
        }
    }
    std::sort(model.patches.begin(), model.patches.end(),
              [](const Patch& a, const Patch& b) { return a.id < b.id; });

    for (Region r : raw.regions) {
        std::vector<RegionSide> sides;
        for (RegionSide side : r.sides) {
            if (side.patch < 0 || static_cast<std::size_t>(side.patch) >= raw.patches.size()) {
                throw InvalidInput(raw.source + ": region '" + r.name + "' names an unknown patch");
            }
            const std::size_t p = static_cast<std::size_t>(side.patch);
            if (patch_surface[p] < 0) {
                continue;  // the patch lost all its triangles
            }
            sides.push_back(RegionSide{patch_id[p], patch_flipped[p] ? !side.front : side.front});
        }
        r.sides = std::move(sides);
        model.regions.push_back(std::move(r));
    }

    model.rebuild_links();
    model.assign_face_regions();

    report.degenerate_triangles = degenerate.count;
    report.duplicate_triangles = duplicate.count;
    report.zero_area_triangles = zero_area.count;
    report.reoriented_triangles = reoriented.count;
    report.split_vertices = split.count;
    for (const Tally* t :
         {&dup, &degenerate, &duplicate, &reoriented, &split, &empty, &zero_area}) {
        if (t->count) {
            report.warnings.push_back(raw.source + ": " + t->message());
        }
    }
    if (options.strict) {
        for (const Tally* t : {&dup, &degenerate, &duplicate, &reoriented, &split, &empty}) {
            if (t->count) {
                throw InvalidInput(raw.source + ": " + t->message() +
                                   " (refused because of --strict)");
            }
        }
    }
    if (!raw.volume.tets.empty()) {
        std::unordered_map<int, int> index;  // canonical point -> volume point
        for (std::size_t t = 0; t < raw.volume.tets.size(); ++t) {
            std::array<int, 4> tet{};
            for (int k = 0; k < 4; ++k) {
                const int idx = raw.volume.tets[t][static_cast<std::size_t>(k)];
                if (idx < 0 || static_cast<std::size_t>(idx) >= n_points) {
                    throw InvalidInput(raw.source + ": tetrahedron " + std::to_string(t + 1) +
                                       ": vertex index out of range");
                }
                const int c = canon[static_cast<std::size_t>(idx)] >= 0
                                  ? canon[static_cast<std::size_t>(idx)]
                                  : idx;
                auto [it, inserted] =
                    index.try_emplace(c, static_cast<int>(model.volume.points.size()));
                if (inserted) {
                    model.volume.points.push_back(raw.points[static_cast<std::size_t>(c)]);
                }
                tet[static_cast<std::size_t>(k)] = it->second;
            }
            model.volume.tets.push_back(tet);
            model.volume.tet_region.push_back(
                t < raw.volume.tet_region.size() ? raw.volume.tet_region[t] : 0);
        }
    }
    if (model.surfaces.empty() && model.volume.empty()) {
        throw InvalidInput(raw.source + ": no triangles");
    }
    if (report_out) {
        *report_out = std::move(report);
    }
    return model;
}

}  // namespace geomesh

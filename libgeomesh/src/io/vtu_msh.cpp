// Writers for viewers and meshers: VTK XML .vtu (ParaView; surface id, patch and regions as
// cell data) and Gmsh .msh 4.1 ASCII (one discrete surface entity per surface and one volume per
// region, with physical groups carrying the names).

#include <algorithm>
#include <map>
#include <set>

#include "format_util.h"
#include "geomesh/core/error.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/io/io.h"

namespace geomesh {

using detail::xml_escape;

void write_vtu(const Model& model, std::ostream& out) {
    const NodeNumbering nodes = number_nodes(model);
    // gm-tet's volume starts with the surface nodes: then the points are written once.
    const bool shared =
        model.volume.surface_points > 0 && model.volume.surface_points == nodes.points.size();
    const std::size_t n_surf_pts = shared ? 0 : nodes.points.size();
    const std::size_t n_pts = n_surf_pts + model.volume.points.size();
    const std::size_t n_tri = model.face_count();
    const std::size_t n_cells = n_tri + model.volume.tets.size();
    std::string b;
    b += "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
         "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n";
    b += "<Piece NumberOfPoints=\"" + std::to_string(n_pts) + "\" NumberOfCells=\"" +
         std::to_string(n_cells) + "\">\n";
    b += "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    auto pt = [&](const Vec3& p) {
        detail::append_point(b, p);
        b += '\n';
    };
    if (!shared) {
        for (const Vec3& p : nodes.points) pt(p);
    }
    for (const Vec3& p : model.volume.points) pt(p);
    b += "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" "
         "format=\"ascii\">\n";
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        for (auto f : s.mesh.faces()) {
            for (auto v : s.mesh.fv_range(f)) {
                b += std::to_string(nodes.index(model, static_cast<int>(si), v)) + ' ';
            }
            b += '\n';
        }
    }
    for (const auto& t : model.volume.tets) {
        for (int k : t) b += std::to_string(n_surf_pts + static_cast<std::size_t>(k)) + ' ';
        b += '\n';
    }
    b += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    std::size_t off = 0;
    for (std::size_t i = 0; i < n_tri; ++i) b += std::to_string(off += 3) + '\n';
    for (std::size_t i = 0; i < model.volume.tets.size(); ++i) b += std::to_string(off += 4) + '\n';
    b += "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n_tri; ++i) b += "5\n";
    for (std::size_t i = 0; i < model.volume.tets.size(); ++i) b += "10\n";
    b += "</DataArray>\n</Cells>\n<CellData Scalars=\"surface_id\">\n";
    auto cell_array = [&](const char* name, auto tri_value, auto tet_value) {
        b += std::string("<DataArray type=\"Int32\" Name=\"") + name + "\" format=\"ascii\">\n";
        for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
            const Surface& s = model.surfaces[si];
            for (auto f : s.mesh.faces()) b += std::to_string(tri_value(s, f)) + '\n';
        }
        for (std::size_t t = 0; t < model.volume.tets.size(); ++t)
            b += std::to_string(tet_value(t)) + '\n';
        b += "</DataArray>\n";
    };
    cell_array(
        "surface_id",
        [](const Surface& s, FaceHandle f) { return s.mesh.property(s.prop.surface_id, f); },
        [](std::size_t) { return -1; });
    cell_array(
        "patch", [](const Surface& s, FaceHandle f) { return s.mesh.property(s.prop.patch, f); },
        [](std::size_t) { return -1; });
    // The region of each tet (-1 on triangles, which have two: region_front, region_back).
    cell_array(
        "region", [](const Surface&, FaceHandle) { return -1; },
        [&](std::size_t t) { return model.volume.tet_region[t]; });
    cell_array(
        "region_front",
        [](const Surface& s, FaceHandle f) { return s.mesh.property(s.prop.region, f)[0]; },
        [&](std::size_t t) { return model.volume.tet_region[t]; });
    cell_array(
        "region_back",
        [](const Surface& s, FaceHandle f) { return s.mesh.property(s.prop.region, f)[1]; },
        [&](std::size_t t) { return model.volume.tet_region[t]; });
    b += "</CellData>\n</Piece>\n</UnstructuredGrid>\n";
    // Names, for ParaView users and for lossless round trips through other tools.
    b += "<!-- geomesh model name=" + xml_escape(model.meta.name) + " -->\n";
    for (const Surface& s : model.surfaces) {
        b += "<!-- geomesh surface id=" + std::to_string(s.id) +
             " kind=" + std::string(to_string(s.kind)) + " name=" + xml_escape(s.name) + " -->\n";
    }
    for (const Region& r : model.regions) {
        b += "<!-- geomesh region id=" + std::to_string(r.id) + " name=" + xml_escape(r.name) +
             " -->\n";
    }
    b += "</VTKFile>\n";
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

namespace {

/// Gmsh's physical groups of a model, in both versions: surfaces (dim 2, tag id+1) and regions
/// with tets (dim 3, tag = the region's id, as in every other format and report: geomesh's
/// regions with tets count from 1, the universe being 0; a model whose ids start lower is
/// shifted so that tags are positive).
struct MshGroups {
    std::set<int> tet_regions;
    int shift = 0;
    std::size_t count = 0;  ///< lines in `names`
    std::string names;      ///< the $PhysicalNames lines
};

MshGroups msh_groups(const Model& model) {
    MshGroups g;
    g.tet_regions.insert(model.volume.tet_region.begin(), model.volume.tet_region.end());
    g.shift = g.tet_regions.empty() || *g.tet_regions.begin() >= 1 ? 0 : 1 - *g.tet_regions.begin();
    for (const Surface& s : model.surfaces) {
        if (s.mesh.n_faces() == 0) continue;
        ++g.count;
        g.names += "2 " + std::to_string(s.id + 1) + " \"" + s.name + "\"\n";
    }
    for (int r : g.tet_regions) {
        std::string name = "region_" + std::to_string(r);
        for (const Region& reg : model.regions) {
            if (reg.id == r) name = reg.name;
        }
        ++g.count;
        g.names += "3 " + std::to_string(r + g.shift) + " \"" + name + "\"\n";
    }
    return g;
}

}  // namespace

void write_msh(const Model& model, std::ostream& out) {
    const NodeNumbering nodes = number_nodes(model);
    std::string b = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
    const MshGroups groups = msh_groups(model);
    const std::set<int>& tet_regions = groups.tet_regions;
    const int shift = groups.shift;
    b += "$PhysicalNames\n" + std::to_string(groups.count) + "\n" + groups.names +
         "$EndPhysicalNames\n";

    // Entities with bounding boxes.
    auto box_text = [](const Box3& bx) {
        std::string t;
        for (int k = 0; k < 3; ++k) {
            detail::append_double(t, bx.lo[k]);
            t += ' ';
        }
        for (int k = 0; k < 3; ++k) {
            detail::append_double(t, bx.hi[k]);
            t += ' ';
        }
        return t;
    };
    std::vector<std::size_t> surf_list;
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        if (model.surfaces[si].mesh.n_faces()) surf_list.push_back(si);
    }
    b += "$Entities\n0 0 " + std::to_string(surf_list.size()) + " " +
         std::to_string(tet_regions.size()) + "\n";
    for (std::size_t si : surf_list) {
        const Surface& s = model.surfaces[si];
        Box3 bx;
        for (auto v : s.mesh.vertices()) bx.extend(s.mesh.point(v));
        b += std::to_string(s.id + 1) + " " + box_text(bx) + "1 " + std::to_string(s.id + 1) +
             " 0\n";
    }
    Box3 vbox;
    for (const Vec3& p : model.volume.points) vbox.extend(p);
    for (int r : tet_regions) {
        b += std::to_string(r + shift) + " " + box_text(vbox) + "1 " + std::to_string(r + shift) +
             " 0\n";
    }
    b += "$EndEntities\n";

    // Nodes: each surface node in the block of the first surface holding it; volume nodes in the
    // block of the first region using them.
    std::vector<int> owner(nodes.points.size(), -1);
    std::map<std::size_t, std::vector<int>> block;  // surface index -> node indices
    for (std::size_t si : surf_list) {
        const Surface& s = model.surfaces[si];
        for (auto v : s.mesh.vertices()) {
            const int i = nodes.index(model, static_cast<int>(si), v);
            if (owner[static_cast<std::size_t>(i)] < 0) {
                owner[static_cast<std::size_t>(i)] = static_cast<int>(si);
                block[si].push_back(i);
            }
        }
    }
    // gm-tet's volume starts with the surface nodes: they keep their tags, so that surface and
    // volume elements share nodes; only the interior points are volume nodes.
    const bool shared =
        model.volume.surface_points > 0 && model.volume.surface_points == nodes.points.size();
    const std::size_t first_own = shared ? model.volume.surface_points : 0;
    std::map<int, std::vector<int>> vblock;
    std::vector<char> vseen(model.volume.points.size(), 0);
    for (std::size_t t = 0; t < model.volume.tets.size(); ++t) {
        for (int k : model.volume.tets[t]) {
            if (static_cast<std::size_t>(k) >= first_own && !vseen[static_cast<std::size_t>(k)]) {
                vseen[static_cast<std::size_t>(k)] = 1;
                vblock[model.volume.tet_region[t]].push_back(k);
            }
        }
    }
    const std::size_t n_nodes = nodes.points.size() + model.volume.points.size() - first_own;
    std::size_t n_blocks = 0;
    for (auto& [si, list] : block) {
        std::sort(list.begin(), list.end());
        ++n_blocks;
    }
    for (auto& [r, list] : vblock) {
        std::sort(list.begin(), list.end());
        ++n_blocks;
    }
    b += "$Nodes\n" + std::to_string(n_blocks) + " " + std::to_string(n_nodes) + " 1 " +
         std::to_string(n_nodes) + "\n";
    for (const auto& [si, list] : block) {
        b += "2 " + std::to_string(model.surfaces[si].id + 1) + " 0 " +
             std::to_string(list.size()) + "\n";
        for (int i : list) b += std::to_string(i + 1) + '\n';
        for (int i : list) {
            detail::append_point(b, nodes.points[static_cast<std::size_t>(i)]);
            b += '\n';
        }
    }
    const std::size_t vbase = shared ? 0 : nodes.points.size();
    for (const auto& [r, list] : vblock) {
        b += "3 " + std::to_string(r + shift) + " 0 " + std::to_string(list.size()) + "\n";
        for (int i : list) b += std::to_string(vbase + static_cast<std::size_t>(i) + 1) + '\n';
        for (int i : list) {
            detail::append_point(b, model.volume.points[static_cast<std::size_t>(i)]);
            b += '\n';
        }
    }
    b += "$EndNodes\n";

    const std::size_t n_elem = model.face_count() + model.volume.tets.size();
    std::map<int, std::vector<std::size_t>> tets_by_region;
    for (std::size_t t = 0; t < model.volume.tets.size(); ++t)
        tets_by_region[model.volume.tet_region[t]].push_back(t);
    b += "$Elements\n" + std::to_string(surf_list.size() + tets_by_region.size()) + " " +
         std::to_string(n_elem) + " 1 " + std::to_string(n_elem) + "\n";
    std::size_t eid = 0;
    for (std::size_t si : surf_list) {
        const Surface& s = model.surfaces[si];
        b += "2 " + std::to_string(s.id + 1) + " 2 " + std::to_string(s.mesh.n_faces()) + "\n";
        for (auto f : s.mesh.faces()) {
            b += std::to_string(++eid);
            for (auto v : s.mesh.fv_range(f))
                b += ' ' + std::to_string(nodes.index(model, static_cast<int>(si), v) + 1);
            b += '\n';
        }
    }
    for (const auto& [r, list] : tets_by_region) {
        b += "3 " + std::to_string(r + shift) + " 4 " + std::to_string(list.size()) + "\n";
        for (std::size_t t : list) {
            b += std::to_string(++eid);
            for (int k : model.volume.tets[t])
                b += ' ' + std::to_string(vbase + static_cast<std::size_t>(k) + 1);
            b += '\n';
        }
    }
    b += "$EndElements\n";
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

/// Gmsh's legacy ASCII format, 2.2, which SeisSol's PUMGen, PyLith's and many other readers
/// still want: one physical group per region (dim 3, tag = region id, shifted positive as in
/// 4.1), per surface (dim 2, tag = id + 1) and per surface's free edges (dim 1, `<surface>_edge`:
/// a fault's tip, as line elements), each element tagged with its group as physical and
/// elementary entity.
void write_msh22(const Model& model, std::ostream& out) {
    const NodeNumbering nodes = number_nodes(model);
    const bool shared =
        model.volume.surface_points > 0 && model.volume.surface_points == nodes.points.size();
    const std::size_t vbase = shared ? 0 : nodes.points.size();
    const MshGroups groups = msh_groups(model);
    // Free edges of each surface: on it alone (fan of one face in the whole model).
    std::vector<std::pair<std::size_t, std::vector<std::array<int, 2>>>> tips;
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        std::vector<std::array<int, 2>> lines;
        for (const auto& [a, c] : detail::free_edges(model, si)) {
            lines.push_back({nodes.index(model, static_cast<int>(si), a) + 1,
                             nodes.index(model, static_cast<int>(si), c) + 1});
        }
        if (!lines.empty()) tips.emplace_back(si, std::move(lines));
    }
    std::string b = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
    std::string phys;
    std::size_t n_phys = 0;
    for (std::size_t k = 0; k < tips.size(); ++k) {
        ++n_phys;
        phys +=
            "1 " + std::to_string(k + 1) + " \"" + model.surfaces[tips[k].first].name + "_edge\"\n";
    }
    b += "$PhysicalNames\n" + std::to_string(n_phys + groups.count) + "\n" + phys + groups.names +
         "$EndPhysicalNames\n";
    const std::size_t n_nodes =
        shared ? model.volume.points.size() : nodes.points.size() + model.volume.points.size();
    b += "$Nodes\n" + std::to_string(n_nodes) + "\n";
    std::size_t id = 0;
    auto node = [&](const Vec3& p) {
        b += std::to_string(++id) + ' ';
        detail::append_point(b, p);
        b += '\n';
    };
    if (!shared) {
        for (const Vec3& p : nodes.points) node(p);
    }
    for (const Vec3& p : model.volume.points) node(p);
    b += "$EndNodes\n";
    std::size_t n_lines = 0;
    for (const auto& [si, lines] : tips) n_lines += lines.size();
    const std::size_t n_elem = n_lines + model.face_count() + model.volume.tets.size();
    b += "$Elements\n" + std::to_string(n_elem) + "\n";
    std::size_t eid = 0;
    for (std::size_t k = 0; k < tips.size(); ++k) {
        const std::string tag = std::to_string(k + 1);
        for (const auto& l : tips[k].second) {
            b += std::to_string(++eid) + " 1 2 " + tag + ' ' + tag + ' ' + std::to_string(l[0]) +
                 ' ' + std::to_string(l[1]) + '\n';
        }
    }
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        const std::string tag = std::to_string(s.id + 1);
        for (auto f : s.mesh.faces()) {
            b += std::to_string(++eid) + " 2 2 " + tag + ' ' + tag;
            for (auto v : s.mesh.fv_range(f))
                b += ' ' + std::to_string(nodes.index(model, static_cast<int>(si), v) + 1);
            b += '\n';
        }
    }
    for (std::size_t t = 0; t < model.volume.tets.size(); ++t) {
        const std::string tag = std::to_string(model.volume.tet_region[t] + groups.shift);
        b += std::to_string(++eid) + " 4 2 " + tag + ' ' + tag;
        for (int k : model.volume.tets[t])
            b += ' ' + std::to_string(vbase + static_cast<std::size_t>(k) + 1);
        b += '\n';
    }
    b += "$EndElements\n";
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

}  // namespace geomesh

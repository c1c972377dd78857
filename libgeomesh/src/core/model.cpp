#include "geomesh/core/model.h"

#include <algorithm>
#include <iostream>

#include "geomesh/core/error.h"

namespace geomesh {

std::string_view to_string(SurfaceKind kind) {
    switch (kind) {
        case SurfaceKind::horizon:
            return "horizon";
        case SurfaceKind::fault:
            return "fault";
        case SurfaceKind::boundary:
            return "boundary";
        case SurfaceKind::extracted:
            return "extracted";
        case SurfaceKind::unknown:
            break;
    }
    return "unknown";
}

SurfaceKind surface_kind_from_string(std::string_view text) {
    std::string t(text);
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
    if (t == "horizon" || t == "top" || t == "base" || t == "unconformity" ||
        t == "intraformational" || t == "stratigraphic" || t == "erosion" || t == "baselap") {
        return SurfaceKind::horizon;
    }
    if (t.find("fault") != std::string::npos) {
        return SurfaceKind::fault;
    }
    if (t == "boundary" || t == "voi" || t == "box") {
        return SurfaceKind::boundary;
    }
    if (t == "extracted") {
        return SurfaceKind::extracted;
    }
    return SurfaceKind::unknown;
}

void assign_kinds(Model& model, const std::string& spec) {
    std::string lower;
    for (Surface& s : model.surfaces) {
        if (s.kind != SurfaceKind::unknown) continue;
        lower = s.name;
        std::transform(lower.begin(), lower.end(), lower.begin(),
                       [](unsigned char c) { return std::tolower(c); });
        if (lower.find("fault") != std::string::npos) s.kind = SurfaceKind::fault;
    }
    std::size_t start = 0;
    while (start <= spec.size()) {
        std::size_t end = spec.find(';', start);
        if (end == std::string::npos) end = spec.size();
        const std::string group = spec.substr(start, end - start);
        start = end + 1;
        if (group.find_first_not_of(" \t") == std::string::npos) continue;
        const auto colon = group.find(':');
        if (colon == std::string::npos) {
            throw InvalidInput("kind: '" + group + "' is not KIND:NAME,... (e.g. fault:F1,F2)");
        }
        std::string kind = group.substr(0, colon);
        kind.erase(0, kind.find_first_not_of(" \t"));
        kind.erase(kind.find_last_not_of(" \t") + 1);
        const SurfaceKind k = surface_kind_from_string(kind);
        if (k == SurfaceKind::unknown || k == SurfaceKind::boundary) {
            throw InvalidInput("kind: unknown kind '" + kind + "' (fault or horizon)");
        }
        std::size_t p = colon + 1;
        while (p <= group.size()) {
            std::size_t q = group.find(',', p);
            if (q == std::string::npos) q = group.size();
            std::string name = group.substr(p, q - p);
            p = q + 1;
            name.erase(0, name.find_first_not_of(" \t"));
            name.erase(name.find_last_not_of(" \t") + 1);
            if (name.empty()) continue;
            const int i = model.find_surface(name);
            if (i < 0) {
                std::string names;
                for (const Surface& s : model.surfaces)
                    names += (names.empty() ? "" : ", ") + s.name;
                throw InvalidInput("kind: no surface called '" + name + "' (there are: " + names +
                                   ")");
            }
            model.surfaces[static_cast<std::size_t>(i)].kind = k;
        }
    }
}

void SurfaceProperties::attach(TriMesh& mesh) {
    auto get = [&mesh](auto& handle, const char* name) {
        if (!mesh.get_property_handle(handle, name)) {
            mesh.add_property(handle, name);
        }
    };
    get(surface_id, "f:surface_id");
    get(patch, "f:patch");
    get(region, "f:region");
    get(edge_flags, "e:flags");
    get(curve, "e:curve");
    get(vertex_flags, "v:flags");
    get(node, "v:node");
    get(spacing, "v:spacing");
    get(curvature, "v:curvature");
}

Surface::Surface() { prop.attach(mesh); }

Surface::Surface(int id_, std::string name_, SurfaceKind kind_)
    : id(id_), name(std::move(name_)), kind(kind_) {
    prop.attach(mesh);
}

Surface::Surface(const Surface& other)
    : id(other.id),
      name(other.name),
      kind(other.kind),
      info(other.info),
      vertex_attributes(other.vertex_attributes),
      mesh(other.mesh) {
    prop.attach(mesh);
}

Surface& Surface::operator=(const Surface& other) {
    if (this != &other) {
        id = other.id;
        name = other.name;
        kind = other.kind;
        info = other.info;
        vertex_attributes = other.vertex_attributes;
        mesh = other.mesh;
        prop.attach(mesh);
    }
    return *this;
}

Surface::Surface(Surface&& other) noexcept
    : id(other.id),
      name(std::move(other.name)),
      kind(other.kind),
      info(std::move(other.info)),
      vertex_attributes(std::move(other.vertex_attributes)),
      mesh(std::move(other.mesh)),
      prop(other.prop) {}

Surface& Surface::operator=(Surface&& other) noexcept {
    id = other.id;
    name = std::move(other.name);
    kind = other.kind;
    info = std::move(other.info);
    vertex_attributes = std::move(other.vertex_attributes);
    mesh = std::move(other.mesh);
    prop = other.prop;
    return *this;
}

Surface::~Surface() = default;

OpenMesh::VPropHandleT<double> Surface::attribute(const std::string& attr) {
    OpenMesh::VPropHandleT<double> h;
    if (!mesh.get_property_handle(h, "v:attr:" + attr)) {
        mesh.add_property(h, "v:attr:" + attr);
        vertex_attributes.push_back(attr);
    }
    return h;
}

OpenMesh::VPropHandleT<double> Surface::find_attribute(const std::string& attr) const {
    OpenMesh::VPropHandleT<double> h;
    mesh.get_property_handle(h, "v:attr:" + attr);
    return h;
}

VertexHandle Surface::add_vertex(const Vec3& p, int node) {
    VertexHandle v = mesh.add_vertex(p);
    mesh.property(prop.node, v) = node;
    mesh.property(prop.vertex_flags, v) = 0;
    mesh.property(prop.spacing, v) = 0.0;
    mesh.property(prop.curvature, v) = 0.0;
    return v;
}

FaceHandle Surface::add_face(VertexHandle a, VertexHandle b, VertexHandle c, int patch_id) {
    // OpenMesh reports a refused face on std::cerr; silence it for the duration of the call.
    FaceHandle f;
    {
        std::streambuf* saved = std::cerr.rdbuf(nullptr);
        f = mesh.add_face(a, b, c);
        std::cerr.rdbuf(saved);
    }
    if (f.is_valid()) {
        mesh.property(prop.surface_id, f) = id;
        mesh.property(prop.patch, f) = patch_id;
        mesh.property(prop.region, f) = OpenMesh::Vec2i(kNoRegion, kNoRegion);
    }
    return f;
}

std::size_t Model::surface_index(int id) const {
    for (std::size_t i = 0; i < surfaces.size(); ++i) {
        if (surfaces[i].id == id) {
            return i;
        }
    }
    throw InvalidInput("no surface with id " + std::to_string(id));
}

int Model::find_surface(std::string_view name) const {
    for (std::size_t i = 0; i < surfaces.size(); ++i) {
        if (surfaces[i].name == name) {
            return static_cast<int>(i);
        }
    }
    return -1;
}

const Patch* Model::find_patch(int id) const {
    for (const Patch& p : patches) {
        if (p.id == id) {
            return &p;
        }
    }
    return nullptr;
}

Surface& Model::add_surface(std::string name, SurfaceKind kind) {
    int id = 0;
    for (const Surface& s : surfaces) {
        id = std::max(id, s.id + 1);
    }
    surfaces.emplace_back(id, std::move(name), kind);
    return surfaces.back();
}

int Model::add_patch(int surface_id, std::string name) {
    int id = 0;
    for (const Patch& p : patches) {
        id = std::max(id, p.id + 1);
    }
    patches.push_back(Patch{id, surface_id, std::move(name)});
    return id;
}

void Model::rebuild_links() { links.rebuild(*this); }

void Model::garbage_collection() {
    for (Surface& s : surfaces) {
        s.mesh.garbage_collection();
    }
    rebuild_links();
}

void Model::assign_face_regions() {
    std::map<int, OpenMesh::Vec2i> by_patch;
    for (const Region& r : regions) {
        for (const RegionSide& side : r.sides) {
            auto [it, inserted] = by_patch.try_emplace(side.patch, kNoRegion, kNoRegion);
            (void)inserted;
            it->second[side.front ? 0 : 1] = r.id;
        }
    }
    for (Surface& s : surfaces) {
        for (auto f : s.mesh.faces()) {
            auto it = by_patch.find(s.mesh.property(s.prop.patch, f));
            s.mesh.property(s.prop.region, f) =
                it == by_patch.end() ? OpenMesh::Vec2i(kNoRegion, kNoRegion) : it->second;
        }
    }
}

std::size_t Model::face_count() const {
    std::size_t n = 0;
    for (const Surface& s : surfaces) {
        n += s.mesh.n_faces();
    }
    return n;
}

std::size_t Model::vertex_count() const {
    std::size_t n = 0;
    for (const Surface& s : surfaces) {
        n += s.mesh.n_vertices();
    }
    return n;
}

int NodeNumbering::index(const Model& model, int s, VertexHandle v) const {
    const Surface& surf = model.surfaces[static_cast<std::size_t>(s)];
    return node_to_index[static_cast<std::size_t>(surf.mesh.property(surf.prop.node, v))];
}

NodeNumbering number_nodes(const Model& model) {
    NodeNumbering n;
    int max_node = -1;
    for (const Surface& s : model.surfaces) {
        for (auto v : s.mesh.vertices()) {
            max_node = std::max(max_node, s.mesh.property(s.prop.node, v));
        }
    }
    n.node_to_index.assign(static_cast<std::size_t>(max_node + 1), -1);
    std::vector<Vec3> pos(static_cast<std::size_t>(max_node + 1));
    for (const Surface& s : model.surfaces) {
        for (auto v : s.mesh.vertices()) {
            int node = s.mesh.property(s.prop.node, v);
            GM_CHECK(node >= 0,
                     "surface " + s.name + ", vertex " + std::to_string(v.idx()) + ": no node id");
            n.node_to_index[static_cast<std::size_t>(node)] = 0;
            pos[static_cast<std::size_t>(node)] = s.mesh.point(v);
        }
    }
    const auto used =
        static_cast<std::size_t>(std::count(n.node_to_index.begin(), n.node_to_index.end(), 0));
    n.index_to_node.reserve(used);
    n.points.reserve(used);
    for (std::size_t node = 0; node < n.node_to_index.size(); ++node) {
        if (n.node_to_index[node] == 0) {
            n.node_to_index[node] = static_cast<int>(n.index_to_node.size());
            n.index_to_node.push_back(static_cast<int>(node));
            n.points.push_back(pos[node]);
        }
    }
    return n;
}

}  // namespace geomesh

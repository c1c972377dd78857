#pragma once
/// \file model.h
/// The geomesh model (DESIGN.md): named surfaces, each an OpenMesh triangle mesh in double
/// precision, tied together by the non-manifold edge-link layer, with patches and regions.
/// Every stage takes and returns a Model.

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "geomesh/core/links.h"
#include "geomesh/core/mesh.h"
#include "geomesh/core/volume.h"

namespace geomesh {

/// What a surface represents geologically.
enum class SurfaceKind { unknown, horizon, fault, boundary, extracted };

/// "horizon", "fault", ... (the spelling used in every file format and report).
std::string_view to_string(SurfaceKind kind);
/// Parses a kind name; GOCAD's geological types (top, normal_fault, boundary, ...) are accepted.
SurfaceKind surface_kind_from_string(std::string_view text);
class Model;
/// Where a surface's kind comes from, first match: `spec` ("KIND:NAME,NAME;KIND:NAME", e.g.
/// "fault:F1,F2;horizon:Top"), else what its file says (TSurf GEOLOGICAL_TYPE, geomesh .obj/.inp
/// metadata; Irap grids are horizons), else its name (containing "fault", any case: a fault);
/// otherwise it stays unknown (treated as a horizon). \throws InvalidInput for a malformed spec,
/// an unknown kind or a name that is no surface of the model.
void assign_kinds(Model& model, const std::string& spec);

/// One named surface: a manifold (possibly open, possibly disconnected) triangle mesh.
/// Where it meets another surface the shared curve is an edge sequence of both (link layer).
class Surface {
public:
    Surface();
    Surface(int id, std::string name, SurfaceKind kind);
    Surface(const Surface& other);
    Surface& operator=(const Surface& other);
    Surface(Surface&&) noexcept;
    Surface& operator=(Surface&&) noexcept;
    ~Surface();

    int id = 0;        ///< stable surface id, written to `f:surface_id` of every face
    std::string name;  ///< unique name within the model
    SurfaceKind kind = SurfaceKind::unknown;
    std::map<std::string, std::string> info;  ///< free metadata kept by readers (e.g. GOCAD type)
    std::vector<std::string> vertex_attributes;  ///< names of per-vertex double properties
                                                 ///< (`v:attr:<name>`), e.g. TSurf PROPERTIES
    TriMesh mesh;
    SurfaceProperties prop;  ///< typed handles of the standard properties of `mesh`

    /// Handle of the per-vertex attribute `name` (added when absent).
    OpenMesh::VPropHandleT<double> attribute(const std::string& name);
    /// Handle of an existing attribute; invalid handle when absent.
    OpenMesh::VPropHandleT<double> find_attribute(const std::string& name) const;

    /// Adds a vertex with node id `node`.
    VertexHandle add_vertex(const Vec3& p, int node);
    /// Adds a face (patch `patch`); returns an invalid handle when OpenMesh refuses it
    /// (a complex vertex or edge).
    FaceHandle add_face(VertexHandle a, VertexHandle b, VertexHandle c, int patch);

    std::size_t face_count() const { return mesh.n_faces(); }
    std::size_t vertex_count() const { return mesh.n_vertices(); }
};

/// A patch: the part of one surface between curves (a GOCAD TFACE part). Regions are bounded by
/// sides of patches.
struct Patch {
    int id = 0;          ///< model-wide patch id, stored in `f:patch`
    int surface_id = 0;  ///< owning surface
    std::string name;    ///< optional (e.g. a GOCAD TFACE type); may be empty
};

/// One side of a patch that bounds a region.
struct RegionSide {
    int patch = 0;
    bool front = true;  ///< true: the region lies on the side the face normals point to
    bool operator==(const RegionSide&) const = default;
};

/// A volume bounded by patch sides. The universe (outside of the model) is a region too.
struct Region {
    int id = 0;
    std::string name;
    std::vector<RegionSide> sides;
    bool is_universe = false;
    std::string unit;  ///< the automatic name without its counter: pieces of one layer share it
};

/// Model-wide metadata kept through every stage.
struct ModelMetadata {
    std::string name;         ///< model name (GOCAD Model3d name, file stem otherwise)
    std::string units = "m";  ///< length unit of the coordinates
    std::string crs;          ///< coordinate system name, when known
    std::vector<std::string> axis_names = {"X", "Y", "Z"};
    bool z_positive_down = false;  ///< GOCAD ZPOSITIVE Depth: the source stored depth; geomesh
                                   ///< keeps the values as read and writes the flag back
};

/// The model: surfaces + link layer + patches + regions + metadata.
class Model {
public:
    std::vector<Surface> surfaces;
    std::vector<Patch> patches;
    std::vector<Region> regions;
    ModelMetadata meta;
    LinkLayer links;
    VolumeMesh volume;  ///< tetrahedra, when a volume mesh has been made or read

    /// Index into `surfaces` of the surface with id `id`; throws InvalidInput when absent.
    std::size_t surface_index(int id) const;
    /// Index of the surface called `name`, or -1.
    int find_surface(std::string_view name) const;
    /// The patch with id `id`, or nullptr.
    const Patch* find_patch(int id) const;

    /// Adds a surface with a fresh id (max + 1) and returns it.
    Surface& add_surface(std::string name, SurfaceKind kind);
    /// Adds a patch of surface `surface_id` with a fresh id and returns its id.
    int add_patch(int surface_id, std::string name = {});

    /// Rebuilds the link layer from the `v:node` properties.
    void rebuild_links();
    /// Runs OpenMesh garbage collection on every surface, then rebuilds the links.
    void garbage_collection();
    /// Writes `f:region` of every face from `regions` (kNoRegion where no region names a side).
    void assign_face_regions();

    std::size_t face_count() const;
    std::size_t vertex_count() const;  ///< sum over surfaces (linked vertices count once each)
};

/// A compact numbering of the model's nodes for writers: index 0..N-1 in node-id order over
/// the nodes that occur in some surface.
struct NodeNumbering {
    std::vector<int> node_to_index;  ///< by node id; -1 when the node does not occur
    std::vector<int> index_to_node;
    std::vector<Vec3> points;  ///< by index
    int index(const Model& model, int s, VertexHandle v) const;
};
NodeNumbering number_nodes(const Model& model);

}  // namespace geomesh

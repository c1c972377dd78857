#pragma once
/// \file mesh.h
/// The OpenMesh triangle mesh every surface uses, in double precision, and the typed per-entity
/// properties of STYLE.md sec. 3. Property names carry an entity prefix (`f:`, `e:`, `v:`).

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <cstdint>

namespace geomesh {

/// OpenMesh traits: double coordinates (float quantises UTM coordinates to centimetres) and the
/// status and previous-halfedge attributes that deletion and collapse need.
struct MeshTraits : public OpenMesh::DefaultTraits {
    using Point = OpenMesh::Vec3d;
    using Normal = OpenMesh::Vec3d;
    VertexAttributes(OpenMesh::Attributes::Status);
    FaceAttributes(OpenMesh::Attributes::Status);
    EdgeAttributes(OpenMesh::Attributes::Status);
    HalfedgeAttributes(OpenMesh::Attributes::PrevHalfedge | OpenMesh::Attributes::Status);
};

using TriMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;
using Vec3 = OpenMesh::Vec3d;
using VertexHandle = OpenMesh::VertexHandle;
using FaceHandle = OpenMesh::FaceHandle;
using EdgeHandle = OpenMesh::EdgeHandle;
using HalfedgeHandle = OpenMesh::HalfedgeHandle;

/// Bits of the `e:flags` edge property.
enum EdgeFlag : std::uint8_t {
    kEdgeRidge = 1u << 0,   ///< dihedral angle beyond the ridge threshold, or an intersection curve
    kEdgeCurve = 1u << 1,   ///< lies on a curve shared with another surface (link layer)
    kEdgeLocked = 1u << 2,  ///< must not be split, collapsed or flipped
    kEdgeBoundary = 1u << 3,  ///< open edge of the surface (one face)
};

/// Bits of the `v:flags` vertex property.
enum VertexFlag : std::uint8_t {
    kVertexCorner = 1u << 0,  ///< corner of a boundary or ridge curve: never moved or removed
    kVertexRidge = 1u << 1,   ///< on a ridge or shared curve: moves only along it
    kVertexLocked = 1u << 2,  ///< must not move
};

/// Sentinel for "no region" in `f:region`.
inline constexpr int kNoRegion = -1;

/// Typed handles of the properties every Surface carries. Created once per mesh by Surface.
struct SurfaceProperties {
    OpenMesh::FPropHandleT<int> surface_id;  ///< "f:surface_id": owning surface id (required)
    OpenMesh::FPropHandleT<int> patch;       ///< "f:patch": model-wide patch id (TFACE part)
    OpenMesh::FPropHandleT<OpenMesh::Vec2i> region;   ///< "f:region": region on the front (normal)
                                                      ///< side [0] and the back side [1]
    OpenMesh::EPropHandleT<std::uint8_t> edge_flags;  ///< "e:flags": EdgeFlag bits
    OpenMesh::EPropHandleT<int> curve;  ///< "e:curve": id of the feature curve the edge
                                        ///< lies on (ids from 1; 0: none), set by stages
    OpenMesh::VPropHandleT<std::uint8_t> vertex_flags;  ///< "v:flags": VertexFlag bits
    OpenMesh::VPropHandleT<int> node;                   ///< "v:node": global node id (link layer)
    OpenMesh::VPropHandleT<double> spacing;    ///< "v:spacing": requested spacing [model units]
    OpenMesh::VPropHandleT<double> curvature;  ///< "v:curvature": largest |principal curvature|

    /// Adds (or finds) every property on `mesh`.
    void attach(TriMesh& mesh);
};

}  // namespace geomesh

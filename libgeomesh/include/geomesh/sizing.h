#pragma once
/// \file sizing.h
/// The sizing field of paper sec. 4.1, shared by gm-remesh and gm-tet: the requested spacing at
/// any point is the minimum of a uniform spacing (global and per surface), a curvature spacing
/// (principal curvatures from a least-squares quadric at each node; Menger curvature along
/// ridges and boundaries) clamped to [min_spacing, max_spacing], point/line/sphere sources with
/// an inner radius of constant spacing and a growth outside it (FLITE style), and a background
/// mesh with spacing at its nodes, interpolated linearly, and (when asked) the thickness: a
/// multiple of the distance to the nearest facing surface, so that a thin layer or fault block
/// is meshed at its own scale. Gradation then limits how fast the spacing grows between
/// adjacent nodes.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "geomesh/core/model.h"
#include "geomesh/params.h"

namespace geomesh {

/// A FLITE-style source: spacing `spacing` within `inner_radius` of the point, segment (line)
/// or sphere centre, doubling every `outer_radius - inner_radius` beyond it.
struct Source {
    enum class Type { point, line, sphere };
    Type type = Type::point;
    Vec3 a{0.0}, b{0.0};        ///< point / sphere centre = a; line = segment a-b
    double spacing = 0.0;       ///< [model units] > 0
    double inner_radius = 0.0;  ///< [model units] >= 0: constant spacing inside
    double outer_radius = 0.0;  ///< [model units] > inner_radius: spacing doubles at this distance
    double at(const Vec3& p) const;  ///< spacing of this source at p
};

struct SizingParams {
    double spacing = 0.0;  ///< [model units] uniform spacing, > 0 unless another
                           ///< control is given
    std::map<std::string, double> surface_spacing;  ///< by surface name or id: overrides
    double curvature_tolerance = 0.0;  ///< [model units] chord deviation allowed; 0 = off
    double min_spacing = 0.0;          ///< [model units] lower clamp of the curvature spacing
    double max_spacing = 0.0;          ///< [model units] upper clamp; 0 = `spacing`
    double gradation = 0.15;           ///< spacing grows at most this much per unit length
    int gradation_passes = 10;         ///< Gauss-Seidel passes of the gradation
    std::vector<Source> sources;
    std::string background;  ///< .vtu (tets or triangles, point data "spacing")
    /// >= 0: the spacing on a surface is at most this times the local thickness: the distance
    /// to the nearest point of the input that faces it (normals within kThicknessFacingDeg of
    /// parallel or antiparallel) across from it (within kThicknessAcrossDeg of its normal): of
    /// another surface (a thin layer, a pinch-out, a thin fault block), of another fault block
    /// of the same horizon (across a fault of small throw), or of the same surface across a
    /// fold; a surface beside it (coplanar patches) or its own neighbourhood is not across.
    /// Not below min_spacing, or an eighth of the surface's spacing when min_spacing is 0.
    /// 0 = off.
    double thickness = 0.0;
};
/// Two surfaces face each other where their normals are within this of parallel (either way);
/// where they meet at a wider angle, the wedge between them is not a thin layer.
constexpr double kThicknessFacingDeg = 30.0;
/// A point is across from q when the direction to it is within this of q's normal: across a
/// fault dipping 30 deg or more from the other block of a horizon, not along the surface.
constexpr double kThicknessAcrossDeg = 60.0;
void validate(const SizingParams& params);

/// JSON keys of SizingParams (also: "surface_spacing" {name: h}, "sources" [...]).
const std::vector<ParamField<SizingParams>>& sizing_fields();
nlohmann::ordered_json to_json(const SizingParams& p);
/// Reads the sizing keys of `j` (others are left to the caller when listed in `extra`).
void sizing_from_json(SizingParams& p,
                      const nlohmann::json& j,
                      const std::vector<std::string>& extra = {});

/// The field, built once per model.
class SizingField {
public:
    explicit SizingField(const SizingParams& params, const Model& model);
    ~SizingField();
    SizingField(SizingField&&) noexcept;
    SizingField& operator=(SizingField&&) noexcept;

    /// Spacing at p on the surface at index `s`, given the curvature there (1/model units).
    double at(int s, const Vec3& p, double curvature) const;
    /// Spacing requested in the volume at p: uniform spacing, sources, background (+inf when
    /// none of them is set).
    double volume_at(const Vec3& p) const;
    /// Whether volume_at varies inside the volume (sources or a background are set), not only
    /// the uniform spacing.
    bool volume_varies() const;
    /// Spacing from curvature alone (+inf when curvature control is off).
    double from_curvature(double curvature) const;
    /// Uniform spacing of surface index `s` (+inf when none).
    double uniform(int s) const;
    bool uses_curvature() const;
    /// Largest spacing that can be requested anywhere (for search radii).
    double max_spacing() const;

    /// What the thickness control found on the input (all zero when it is off): the points
    /// where it measured the thickness, those where it lowered the spacing, the smallest
    /// spacing it set and where (the point, its surface and the surface facing it), and the
    /// seconds it took.
    struct ThicknessSummary {
        std::size_t samples = 0, limited = 0;
        double min_spacing = 0.0, seconds = 0.0;
        Vec3 at{0.0, 0.0, 0.0};
        std::string surface, facing;
    };
    ThicknessSummary thickness_summary() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// Largest |principal curvature| at every vertex of surface `s` (`v:curvature`): quadric fit
/// over the 2-ring (Eigen); along ridge, curve and boundary edges the Menger curvature of the
/// curve. \pre detect_features() has flagged the features.
void compute_curvature(Model& model, int s);

/// Sets `v:spacing` of every vertex from the field, then applies gradation over the edges of
/// all surfaces (linked nodes take the minimum of their occurrences).
/// \returns the largest spacing ratio between neighbours after gradation.
double assign_spacing(Model& model, const SizingField& field, double gradation, int passes);

}  // namespace geomesh

#pragma once
/// \file quality.h
/// The paper's mesh measures (sec. 6, Figs. 7, 8, 13, 17): normalised edge length against the
/// requested spacing (band [1/sqrt 2, sqrt 2]), ratio of shortest to longest edge at a node
/// (band [0.5, 1]), minimum angle of each triangle (band [30, 60] deg), and for tetrahedra the
/// minimum dihedral angle (share below 30 deg); plus edge topology counts and self-intersecting
/// triangle pairs. Every stage's report uses these functions.

#include <array>
#include <cstddef>
#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "geomesh/core/model.h"

namespace geomesh {

/// A distribution of one measure with its band of acceptable values.
struct Distribution {
    std::size_t count = 0;
    double min = std::numeric_limits<double>::quiet_NaN();
    double max = std::numeric_limits<double>::quiet_NaN();
    double mean = std::numeric_limits<double>::quiet_NaN();
    double band_lo = 0.0, band_hi = 0.0;  ///< acceptable range
    std::size_t in_band = 0;
    double hist_lo = 0.0, hist_hi = 1.0;  ///< histogram range; values outside go to the end bins
    std::vector<std::size_t> bins;
    double share_in_band() const { return count ? double(in_band) / double(count) : 0.0; }
};

/// Accumulates values into a Distribution.
class DistributionBuilder {
public:
    DistributionBuilder(
        double band_lo, double band_hi, double hist_lo, double hist_hi, std::size_t bins);
    void add(double value);
    Distribution finish() const;

private:
    Distribution d_;
    double sum_ = 0.0;
};

/// Edge-topology counts over one surface or the whole model (model edges by node pair).
struct EdgeCounts {
    std::size_t edges = 0;
    std::size_t open = 0;          ///< one face around the model edge
    std::size_t manifold = 0;      ///< two faces
    std::size_t non_manifold = 0;  ///< more than two faces
};

struct SurfaceQuality {
    int id = 0;
    std::string name;
    std::size_t vertices = 0, triangles = 0;
    std::size_t degenerate = 0;                  ///< zero-area triangles
    std::size_t self_intersecting_pairs = 0;     ///< pairs of this surface's faces that intersect
                                                 ///< (overall: all pairs)
    std::size_t crossing_pairs_with_others = 0;  ///< pairs of one face of this surface and one
                                                 ///< of another that intersect
    Distribution edge_length;    ///< normalised when a spacing is known, else absolute
    Distribution node_ratio;     ///< shortest / longest edge at each node
    Distribution min_angle_deg;  ///< minimum angle of each triangle
    EdgeCounts edges;
};

struct QualityParams {
    double spacing = 0.0;            ///< > 0: normalise edge lengths by it; 0: use `v:spacing` when
                                     ///< set on the vertices, else report absolute lengths
    bool self_intersections = true;  ///< search self-intersecting triangle pairs (exact)
    std::size_t bins = 20;           ///< histogram bins per measure
};
void validate(const QualityParams& params);

struct QualityReport {
    bool normalised = false;  ///< edge lengths are normalised by a spacing
    std::vector<SurfaceQuality> surfaces;
    SurfaceQuality overall;                    ///< id -1; edge counts over model edges (by node)
    std::size_t self_intersecting_pairs = 0;   ///< all pairs of intersecting faces
    std::size_t self_intersecting_within = 0;  ///< pairs inside one surface
    std::vector<std::array<std::size_t, 4>> self_intersection_examples;  ///< (s, f, s, f)
    std::size_t regions = 0;
};

QualityReport measure_quality(const Model& model, const QualityParams& params = {});

/// Model edge counts (open / manifold / non-manifold) over all surfaces, by node pair.
EdgeCounts model_edge_counts(const Model& model);

/// Triangle angles in degrees.
std::array<double, 3> triangle_angles_deg(const Vec3& a, const Vec3& b, const Vec3& c);

/// Minimum dihedral angle of a tetrahedron [deg].
double tet_min_dihedral_deg(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

/// Self-intersecting pairs of triangles of the model (faces of all surfaces), found with box
/// intersection and exact predicates. Faces that share nodes intersect only if they meet beyond
/// the shared vertex or edge. `examples` gets up to `max_examples` pairs (s, f, s, f);
/// `within_surfaces` the number of pairs whose faces belong to the same surface (separate
/// surfaces that cross before gm-intersect make the others).
std::size_t count_self_intersections(const Model& model,
                                     std::vector<std::array<std::size_t, 4>>* examples = nullptr,
                                     std::size_t max_examples = 10,
                                     std::size_t* within_surfaces = nullptr,
                                     std::vector<std::size_t>* per_surface = nullptr);

/// Every self-intersecting pair of faces (surface, face, surface, face), as
/// count_self_intersections finds them, sorted by the first face.
std::vector<std::array<std::size_t, 4>> self_intersecting_face_pairs(const Model& model);

/// Whether two non-degenerate triangles meet anywhere other than in the nodes they share (node
/// ids decide what is shared), exactly.
bool triangles_meet(const std::array<Vec3, 3>& a,
                    const std::array<int, 3>& a_nodes,
                    const std::array<Vec3, 3>& b,
                    const std::array<int, 3>& b_nodes);

nlohmann::json to_json(const Distribution& d);
nlohmann::json to_json(const QualityReport& r);

/// One histogram as an SVG figure like the paper's (band shaded).
std::string histogram_svg(const Distribution& d,
                          const std::string& title,
                          const std::string& xlabel);

}  // namespace geomesh

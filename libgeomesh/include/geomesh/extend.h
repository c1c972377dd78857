#pragma once
/// \file extend.h
/// Gap closure (paper sec. 3.4, Algorithm 2): the open edges of a surface (a horizon) that stop
/// short of a fixed surface (a fault, a face of the domain) by less than the surface's tolerance
/// are extended to it. Open loops are broken into segments at corner nodes (where adjacent open
/// edges turn sharply); along each segment, every node whose outward direction (in the surface's
/// tangent plane, perpendicular to the border: the extension follows the border strip's dip
/// and azimuth) meets a fixed surface within the tolerance is extended to the point where it
/// meets it (plus an optional overshoot), the new strip triangulated at the local edge length,
/// as a patch of its own. A strip that would cross another surface or the surface itself
/// (exact test) is not made. Jagged borders (grids cut along a wiggling line) are made
/// extendable first: spikes removed, notches near faults filled; rays that reach a fault go
/// square to it; open edges across a fault are fanned to the ray of their node short of it.
/// Surfaces stay separate: gm-intersect then makes the curves.

#include <map>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "geomesh/core/model.h"

namespace geomesh {

struct ExtendParams {
    double tolerance = 0.0;  ///< > 0: the default close proximity [model units]
    /// Per surface name or kind ("horizon", "fault"): its own tolerance.
    std::map<std::string, double> tolerances;
    std::vector<std::string> fixed;  ///< names of surfaces that stay as they are (faults always)
    bool extend_faults = false;      ///< faults are extended too (to other faults, the domain)
    double corner_angle_deg = 45.0;  ///< (0, 180): adjacent open edges turning more than this
                                     ///< meet at a corner node
    double overshoot = 0.0;  ///< >= 0: how far beyond the fixed surface an extension goes, as a
                             ///< fraction of the local edge length (0: exactly to it; gm-intersect
                             ///< snaps the ends onto it)
};
/// \throws InvalidInput naming the bad value.
void validate(const ExtendParams& params);

/// Where an open edge was left open: too far from every fixed surface, or its strip would cross.
struct ExtendOpen {
    std::string surface;
    Vec3 at;
    std::string why;
};

struct ExtendSurfaceReport {
    std::string name;
    double tolerance = 0.0;
    std::size_t spikes_removed = 0;  ///< border faces sticking out at a tip under 60 deg, removed
    std::size_t crossings_closed =
        0;                           ///< open edges across a fault, fanned to the short node's ray
    std::size_t notches_filled = 0;  ///< triangles added across steps of the border (over 200 deg)
    std::size_t open_edges = 0, segments = 0, corners = 0;
    std::size_t nodes_extended = 0, strip_triangles = 0;
    std::size_t refused_crossing = 0;  ///< strip edges not made: they would cross a surface
    std::size_t already_crossing = 0;  ///< open edges whose faces already cross a fixed surface
    std::size_t corner_points = 0;     ///< strips that reach out to where two fixed surfaces meet
    std::size_t refused_corner_points = 0;  ///< such corners not made: they would cross a surface
    std::size_t left_open = 0;              ///< open edges left (no fixed surface within tolerance)
    double longest_extension = 0.0;
};

struct ExtendReport {
    std::vector<ExtendSurfaceReport> surfaces;
    std::vector<ExtendOpen> open_examples;  ///< the first few open edges left
    std::size_t fixed_surfaces = 0;
};

/// Extends the surfaces of `model` that are not fixed towards the fixed ones and `bounds` (the
/// domain's faces, as bounding_surfaces makes them; may be empty). \throws InvalidInput: a
/// fixed name that is no surface, no surface to extend, no fixed surface at all.
ExtendReport extend_surfaces(Model& model, const Model& bounds, const ExtendParams& params);

nlohmann::json to_json(const ExtendReport& report);

}  // namespace geomesh

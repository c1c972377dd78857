// Volume meshing driver: surface check, PLC, engine, region labelling, verification, quality.

#include "geomesh/tet.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "engine_common.h"
#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"

namespace geomesh {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

using detail::face_opposite;
using detail::TriKey;
using detail::TriKeyHash;

std::uint64_t edge_key(int a, int b) {
    if (a > b) std::swap(a, b);
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
           static_cast<std::uint32_t>(b);
}

/// One surface triangle over numbered nodes.
struct FlatTriangle {
    std::array<int, 3> v{};
    int surface = 0;  // index into model.surfaces
    FaceHandle face;
    int patch = 0;
    OpenMesh::Vec2i region{kNoRegion, kNoRegion};  // front, back
};

std::vector<FlatTriangle> flatten(const Model& model, const NodeNumbering& nodes) {
    std::vector<FlatTriangle> out;
    out.reserve(model.face_count());
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        for (auto f : s.mesh.faces()) {
            FlatTriangle t;
            int k = 0;
            for (auto v : s.mesh.fv_range(f))
                t.v[static_cast<std::size_t>(k++)] = nodes.index(model, static_cast<int>(si), v);
            t.surface = static_cast<int>(si);
            t.face = f;
            t.patch = s.mesh.property(s.prop.patch, f);
            t.region = s.mesh.property(s.prop.region, f);
            out.push_back(t);
        }
    }
    return out;
}

double signed_volume6(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    return OpenMesh::dot(OpenMesh::cross(b - a, c - a), d - a);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Parameters

const std::vector<ParamField<TetParams>>& tet_fields() {
    static const std::vector<ParamField<TetParams>> kFields = {
        {"engine", &TetParams::engine,
         "volume engine: tetgen (TetGen 1.5 library, deterministic) or hxt (Gmsh 4.8's HXT: "
         "deterministic on one thread)"},
        {"threads", &TetParams::threads,
         "threads of the hxt engine, 1..64 (more than one: the mesh changes from run to run)"},
        {"engine_regions", &TetParams::engine_regions,
         "tetgen: mesh each region in a process of its own where the regions cover the model "
         "(every side of every surface patch a region's or the outside's), several at a time; "
         "the same mesh for any number at a time"},
        {"engine_processes", &TetParams::engine_processes,
         "tetgen: regions meshed at a time, 0..64 (0: one per core)"},
        {"radius_edge", &TetParams::radius_edge,
         "quality bound: circumradius / shortest edge of each tet (> 1; 0 = no quality "
         "refinement)"},
        {"min_dihedral_deg", &TetParams::min_dihedral_deg,
         "quality bound: minimum dihedral angle the refinement aims at [deg]"},
        {"optimise_level", &TetParams::optimise_level,
         "mesh optimisation effort 0..10 (flips and smoothing of interior nodes)"},
        {"sizing", &TetParams::sizing,
         "refine to the spacing: the surface nodes' edge lengths, graded into the volume, "
         "with sources, background and --spacing"},
        {"gradation", &TetParams::gradation,
         "interior spacing grows at most this much per unit length away from the surface"},
        {"max_tets", &TetParams::max_tets, "stop refining beyond about this many tetrahedra"},
        {"timeout_s", &TetParams::timeout_s,
         "stop the engine after this many seconds, all its runs together [s]"},
        {"optimise", &TetParams::optimise,
         "after the engine: remove slivers by flips (2-3, edge removal) and smoothing of "
         "interior points, never touching the surface"},
        {"optimise_passes", &TetParams::optimise_passes,
         "sweeps of the sliver removal (flips, smoothing, insertion), 1..100"},
        {"optimise_threads", &TetParams::optimise_threads,
         "threads of the sliver removal and size adaptation, one region each at a time (0: one "
         "per core, at most 64); the mesh is the same for any number"},
        {"adapt_sizes", &TetParams::adapt_sizes,
         "with sizing, after the engine: split interior edges longer than sqrt(2) of the "
         "spacing and collapse interior points along edges shorter than 1/sqrt(2) of it"},
        {"check_input", &TetParams::check_input,
         "check the surface (closed regions, self-intersections) before meshing"},
        {"warn_angle_deg", &TetParams::warn_angle_deg,
         "report surface triangles with a smaller angle [deg]; they turn quality refinement "
         "off"},
        {"refine_bad_surface", &TetParams::refine_bad_surface,
         "refine for quality even when the surface has triangles below warn_angle_deg"},
    };
    return kFields;
}

nlohmann::ordered_json to_json(const TetParams& p) { return params_to_json(p, tet_fields()); }

void validate(const TetParams& p) {
    if (p.engine != "tetgen" && p.engine != "hxt") {
        throw InvalidInput("engine must be 'tetgen' or 'hxt', not '" + p.engine + "'");
    }
    if (p.engine_processes < 0 || p.engine_processes > 64) {
        throw InvalidInput("engine_processes must be in 0..64, not " +
                           std::to_string(p.engine_processes));
    }
    if (p.threads < 1 || p.threads > 64) {
        throw InvalidInput("threads must be in 1..64, not " + std::to_string(p.threads));
    }
    if (p.radius_edge != 0.0 && !(p.radius_edge > 1.0 && p.radius_edge < 100.0)) {
        throw InvalidInput("radius_edge must be 0 (off) or in (1, 100), not " +
                           std::to_string(p.radius_edge));
    }
    if (!(p.min_dihedral_deg >= 0.0 && p.min_dihedral_deg <= 70.0)) {
        throw InvalidInput("min_dihedral_deg must be in [0, 70], not " +
                           std::to_string(p.min_dihedral_deg));
    }
    if (p.optimise_level < 0 || p.optimise_level > 10) {
        throw InvalidInput("optimise_level must be in 0..10, not " +
                           std::to_string(p.optimise_level));
    }
    if (p.optimise_threads < 0 || p.optimise_threads > 64) {
        throw InvalidInput("optimise_threads must be in 0..64, not " +
                           std::to_string(p.optimise_threads));
    }
    if (p.optimise_passes < 1 || p.optimise_passes > 100) {
        throw InvalidInput("optimise_passes must be in 1..100, not " +
                           std::to_string(p.optimise_passes));
    }
    if (!(p.gradation > 0.0 && p.gradation <= 10.0)) {
        throw InvalidInput("gradation must be in (0, 10], not " + std::to_string(p.gradation));
    }
    if (!(p.max_tets >= 10.0 && p.max_tets <= 2.0e9)) {
        throw InvalidInput("max_tets must be in [10, 2e9], not " + std::to_string(p.max_tets));
    }
    if (!(p.timeout_s > 0.0)) {
        throw InvalidInput("timeout_s must be positive, not " + std::to_string(p.timeout_s));
    }
    if (!(p.warn_angle_deg >= 0.0 && p.warn_angle_deg < 60.0)) {
        throw InvalidInput("warn_angle_deg must be in [0, 60), not " +
                           std::to_string(p.warn_angle_deg));
    }
}

// ---------------------------------------------------------------------------------------------
// Surface check

SurfaceCheck check_surface_for_volume(const Model& model, const TetParams& params) {
    SurfaceCheck c;
    const NodeNumbering nodes = number_nodes(model);
    const std::vector<FlatTriangle> tris = flatten(model, nodes);
    c.triangles = tris.size();
    if (tris.empty()) {
        c.problems.push_back("the model has no surface triangle");
        return c;
    }
    auto where = [&](const FlatTriangle& t) {
        const Surface& s = model.surfaces[static_cast<std::size_t>(t.surface)];
        const Vec3 centre = (nodes.points[static_cast<std::size_t>(t.v[0])] +
                             nodes.points[static_cast<std::size_t>(t.v[1])] +
                             nodes.points[static_cast<std::size_t>(t.v[2])]) /
                            3.0;
        return "surface '" + s.name + "' triangle " + std::to_string(t.face.idx()) + " at " +
               format_point(centre);
    };
    // Degenerate and poorly shaped triangles.
    c.min_angle_deg = 180.0;
    const FlatTriangle* worst = nullptr;
    std::size_t reported = 0;
    for (const FlatTriangle& t : tris) {
        const Vec3& a = nodes.points[static_cast<std::size_t>(t.v[0])];
        const Vec3& b = nodes.points[static_cast<std::size_t>(t.v[1])];
        const Vec3& d = nodes.points[static_cast<std::size_t>(t.v[2])];
        if (collinear(a, b, d)) {
            ++c.degenerate;
            if (reported++ < 5) c.problems.push_back(where(t) + " is degenerate (zero area)");
            continue;
        }
        const auto ang = triangle_angles_deg(a, b, d);
        const double m = std::min({ang[0], ang[1], ang[2]});
        if (m < c.min_angle_deg) {
            c.min_angle_deg = m;
            worst = &t;
        }
        if (m < params.warn_angle_deg) ++c.below_warn_angle;
    }
    if (c.degenerate > 5) {
        c.problems.push_back(std::to_string(c.degenerate) + " degenerate triangles in all");
    }
    if (c.below_warn_angle > 0 && worst) {
        c.warnings.push_back(std::to_string(c.below_warn_angle) +
                             " surface triangles have an angle below " +
                             std::to_string(params.warn_angle_deg) + " deg (the worst, " +
                             std::to_string(c.min_angle_deg) + " deg, is " + where(*worst) +
                             "); the volume mesh keeps them: remesh the surface first (gm-remesh)");
    }
    // Open edges (by node pair over all surfaces).
    std::unordered_map<std::uint64_t, int> fan;
    fan.reserve(tris.size() * 2);
    for (const FlatTriangle& t : tris) {
        for (int k = 0; k < 3; ++k)
            ++fan[edge_key(t.v[static_cast<std::size_t>(k)],
                           t.v[static_cast<std::size_t>((k + 1) % 3)])];
    }
    const FlatTriangle* open_example = nullptr;
    for (const FlatTriangle& t : tris) {
        for (int k = 0; k < 3 && !open_example; ++k) {
            if (fan[edge_key(t.v[static_cast<std::size_t>(k)],
                             t.v[static_cast<std::size_t>((k + 1) % 3)])] == 1)
                open_example = &t;
        }
    }
    for (const auto& [key, count] : fan) {
        if (count == 1) ++c.open_edges;
    }
    if (c.open_edges > 0) {
        c.warnings.push_back(std::to_string(c.open_edges) +
                             " open surface edges (kept as free edges inside their region, e.g. "
                             "a fault tip), e.g. on " +
                             where(*open_example));
    }
    // Closed regions: each region's boundary, oriented out of it, balances every edge.
    for (const Region& r : model.regions) {
        if (r.is_universe || r.sides.empty()) continue;
        std::map<int, bool> side_of_patch;  // patch -> front; both sides: erased below
        std::set<int> both;
        for (const RegionSide& s : r.sides) {
            auto [it, inserted] = side_of_patch.emplace(s.patch, s.front);
            if (!inserted && it->second != s.front) both.insert(s.patch);
        }
        std::unordered_map<std::uint64_t, long> balance;
        for (const FlatTriangle& t : tris) {
            auto it = side_of_patch.find(t.patch);
            if (it == side_of_patch.end() || both.count(t.patch)) continue;
            // Front: the region is on the normal side, so the outward orientation is reversed.
            const int sign = it->second ? -1 : 1;
            for (int k = 0; k < 3; ++k) {
                const int a = t.v[static_cast<std::size_t>(k)],
                          b = t.v[static_cast<std::size_t>((k + 1) % 3)];
                balance[edge_key(a, b)] += (a < b ? sign : -sign);
            }
        }
        std::size_t unmatched = 0;
        std::uint64_t example = 0;
        for (const auto& [key, b] : balance) {
            if (b != 0) {
                if (unmatched++ == 0 || key < example) example = key;
            }
        }
        if (unmatched > 0) {
            const int a = static_cast<int>(example >> 32),
                      b = static_cast<int>(example & 0xffffffffu);
            const Vec3 mid = (nodes.points[static_cast<std::size_t>(a)] +
                              nodes.points[static_cast<std::size_t>(b)]) /
                             2.0;
            std::string on;
            for (const FlatTriangle& t : tris) {
                if (side_of_patch.count(t.patch) &&
                    std::count(t.v.begin(), t.v.end(), a) + std::count(t.v.begin(), t.v.end(), b) ==
                        2) {
                    on = " on surface '" +
                         model.surfaces[static_cast<std::size_t>(t.surface)].name + "'";
                    break;
                }
            }
            c.problems.push_back("region '" + r.name +
                                 "' is not closed: " + std::to_string(unmatched) +
                                 " edges of its boundary are not matched, e.g. the edge at " +
                                 format_point(mid) + on);
        }
    }
    // Self-intersections (exact).
    std::vector<std::array<std::size_t, 4>> examples;
    c.self_intersecting = count_self_intersections(model, &examples, 5);
    for (const auto& e : examples) {
        const Surface& a = model.surfaces[e[0]];
        const Surface& b = model.surfaces[e[2]];
        const FaceHandle fa(static_cast<int>(e[1]));
        Vec3 centre(0.0);
        for (auto v : a.mesh.fv_range(fa)) centre += a.mesh.point(v) / 3.0;
        c.problems.push_back("surface '" + a.name + "' triangle " + std::to_string(e[1]) +
                             " intersects surface '" + b.name + "' triangle " +
                             std::to_string(e[3]) + " near " + format_point(centre));
    }
    if (c.self_intersecting > 0) {
        // What helps depends on where the crossings came from. A model with regions was made
        // conforming once: intersecting it again would cut every crossing into slivers and
        // lens regions, so the step that made them has to be redone instead.
        const bool conformed = !model.regions.empty();
        c.problems.push_back(
            std::to_string(c.self_intersecting) + " intersecting triangle pairs in all. " +
            (conformed
                 ? "The model has regions, so it was conforming once: the crossings were made "
                   "after gm-intersect (by a remesher or an edit). Remesh gm-intersect's output "
                   "again with gm-remesh, which refuses to make crossings, or mend the "
                   "surfaces named above; running gm-intersect on this model again would cut "
                   "each crossing into slivers and extra regions"
                 : "The surfaces were never made to conform: run gm-intersect on them first "
                   "(with --box or --polygon to close the regions)"));
    }
    return c;
}

// ---------------------------------------------------------------------------------------------
// Volume quality

namespace {

/// Circumradius over three times the inradius of a tet (1 when regular; +inf when flat).
double aspect_ratio(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, double* inradius) {
    const Vec3 u = b - a, v = c - a, w = d - a;
    const double v6 = std::abs(OpenMesh::dot(u, OpenMesh::cross(v, w)));
    const double area = 0.5 * (OpenMesh::cross(u, v).norm() + OpenMesh::cross(u, w).norm() +
                               OpenMesh::cross(v, w).norm() + OpenMesh::cross(c - b, d - b).norm());
    const double r = area > 0.0 ? 0.5 * v6 / area : 0.0;  // 3 V / A, V = v6 / 6
    *inradius = r;
    if (v6 <= 0.0) return std::numeric_limits<double>::infinity();
    // Circumcentre relative to a: (|u|^2 (v x w) + |v|^2 (w x u) + |w|^2 (u x v)) / (2 u.(v x w)).
    const Vec3 num = u.sqrnorm() * OpenMesh::cross(v, w) + v.sqrnorm() * OpenMesh::cross(w, u) +
                     w.sqrnorm() * OpenMesh::cross(u, v);
    const double R = num.norm() / (2.0 * v6);
    return R / (3.0 * r);
}

}  // namespace

VolumeValidation validate_volume(const Model& model, std::size_t inverted) {
    VolumeValidation val;
    const VolumeMesh& vm = model.volume;
    val.units = model.meta.units;
    val.crs = model.meta.crs;
    val.z_positive_down = model.meta.z_positive_down;
    DistributionBuilder ar(1.0, 4.0, 1.0, 5.0, 16);
    val.min_inradius = vm.tets.empty() ? 0.0 : std::numeric_limits<double>::infinity();
    for (const auto& c : vm.tets) {
        double r = 0.0;
        const double x = aspect_ratio(vm.points[static_cast<std::size_t>(c[0])],
                                      vm.points[static_cast<std::size_t>(c[1])],
                                      vm.points[static_cast<std::size_t>(c[2])],
                                      vm.points[static_cast<std::size_t>(c[3])], &r);
        ar.add(x);
        val.aspect_above_2 += x > 2.0 ? 1 : 0;
        val.aspect_above_4 += x > 4.0 ? 1 : 0;
        val.min_inradius = std::min(val.min_inradius, r);
    }
    val.aspect_ratio = ar.finish();
    std::set<int> known;
    for (const Region& r : model.regions) known.insert(r.id);
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        const int r = t < vm.tet_region.size() ? vm.tet_region[t] : kNoRegion;
        if (!known.count(r)) ++val.tets_without_region;
    }
    // Faces: sorted corner triples, each with its count.
    std::vector<std::array<int, 3>> faces;
    faces.reserve(4 * vm.tets.size());
    for (const auto& c : vm.tets) {
        for (int k = 0; k < 4; ++k) {
            std::array<int, 3> f{c[static_cast<std::size_t>((k + 1) % 4)],
                                 c[static_cast<std::size_t>((k + 2) % 4)],
                                 c[static_cast<std::size_t>((k + 3) % 4)]};
            std::sort(f.begin(), f.end());
            faces.push_back(f);
        }
    }
    std::sort(faces.begin(), faces.end());
    const bool shared = vm.surface_points > 0;
    std::unordered_set<TriKey, TriKeyHash> surface;
    std::vector<std::vector<int>> faults_at;  // by surface point: the fault surfaces through it
    if (shared) {
        const NodeNumbering nodes = number_nodes(model);
        // A triangle of two surfaces would be in two groups (two side sets, two tags).
        for (const FlatTriangle& t : flatten(model, nodes)) {
            if (!surface.insert(TriKey(t.v[0], t.v[1], t.v[2])).second) ++val.faces_in_two_surfaces;
        }
        faults_at.resize(vm.surface_points);
        for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
            const Surface& s = model.surfaces[si];
            if (s.kind != SurfaceKind::fault) continue;
            for (auto v : s.mesh.vertices()) {
                const int i = nodes.index(model, static_cast<int>(si), v);
                if (i < 0 || static_cast<std::size_t>(i) >= faults_at.size()) continue;
                auto& list = faults_at[static_cast<std::size_t>(i)];
                if (std::find(list.begin(), list.end(), int(si)) == list.end())
                    list.push_back(int(si));
            }
        }
        val.untagged_boundary_faces = 0;
    }
    // A split surface's sides are faces on twins: they are checked as the points they copy.
    const std::vector<int> origin = vm.point_origin();
    auto o = [&](int k) { return origin[static_cast<std::size_t>(k)]; };
    for (std::size_t i = 0; i < faces.size();) {
        std::size_t j = i + 1;
        while (j < faces.size() && faces[j] == faces[i]) ++j;
        if (j - i > 2) ++val.overshared_faces;
        if (j - i == 1 && shared &&
            !surface.count(TriKey(o(faces[i][0]), o(faces[i][1]), o(faces[i][2]))))
            ++val.untagged_boundary_faces;
        i = j;
    }
    if (shared) {
        for (std::size_t t = 0; t < vm.tets.size(); ++t) {
            std::array<int, 4> c = vm.tets[t];
            for (int& k : c) k = o(k);
            if (std::any_of(c.begin(), c.end(),
                            [&](int k) { return static_cast<std::size_t>(k) >= faults_at.size(); }))
                continue;
            for (int f : faults_at[static_cast<std::size_t>(c[0])]) {
                bool all = true;
                for (int k = 1; k < 4 && all; ++k) {
                    const auto& l =
                        faults_at[static_cast<std::size_t>(c[static_cast<std::size_t>(k)])];
                    all = std::find(l.begin(), l.end(), f) != l.end();
                }
                if (!all) continue;
                if (val.on_one_fault++ < 5) {
                    Vec3 centre(0.0);
                    for (int k : c) centre += vm.points[static_cast<std::size_t>(k)] / 4.0;
                    val.on_one_fault_examples.push_back(
                        "tet " + std::to_string(t) + " on fault '" +
                        model.surfaces[static_cast<std::size_t>(f)].name + "' at " +
                        format_point(centre));
                }
                break;
            }
        }
    }
    val.ok = inverted == 0 && val.on_one_fault == 0 && val.untagged_boundary_faces <= 0 &&
             val.overshared_faces == 0 && val.tets_without_region == 0 &&
             val.faces_in_two_surfaces == 0;
    return val;
}

nlohmann::json to_json(const VolumeValidation& v) {
    nlohmann::json j = {
        {"ok", v.ok},
        {"aspect_ratio", to_json(v.aspect_ratio)},
        {"aspect_ratio_above_2", v.aspect_above_2},
        {"aspect_ratio_above_4", v.aspect_above_4},
        {"min_inradius", v.min_inradius},
        {"tets_on_one_fault", v.on_one_fault},
        {"tets_on_one_fault_examples", v.on_one_fault_examples},
        {"overshared_faces", v.overshared_faces},
        {"faces_in_two_surfaces", v.faces_in_two_surfaces},
        {"tets_without_region", v.tets_without_region},
        {"units", v.units},
        {"crs", v.crs.empty() ? nlohmann::json(nullptr) : nlohmann::json(v.crs)},
        {"z", v.z_positive_down ? "depth (positive down)" : "elevation (positive up)"}};
    j["untagged_boundary_faces"] = v.untagged_boundary_faces < 0
                                       ? nlohmann::json(nullptr)
                                       : nlohmann::json(v.untagged_boundary_faces);
    return j;
}

VolumeQuality measure_volume(const Model& model, const std::vector<double>& target) {
    VolumeQuality q;
    const VolumeMesh& vm = model.volume;
    q.points = vm.points.size();
    q.tets = vm.tets.size();
    DistributionBuilder dihedral(30.0, 180.0, 0.0, 90.0, 18);
    std::map<int, RegionVolume> by_region;
    std::unordered_set<TriKey, TriKeyHash> surface;
    if (vm.surface_points > 0) {
        const NodeNumbering nodes = number_nodes(model);
        for (const FlatTriangle& t : flatten(model, nodes))
            surface.insert(TriKey(t.v[0], t.v[1], t.v[2]));
    }
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        const auto& c = vm.tets[t];
        const Vec3& a = vm.points[static_cast<std::size_t>(c[0])];
        const Vec3& b = vm.points[static_cast<std::size_t>(c[1])];
        const Vec3& d = vm.points[static_cast<std::size_t>(c[2])];
        const Vec3& e = vm.points[static_cast<std::size_t>(c[3])];
        if (orientation(a, b, d, e) <= 0) ++q.inverted;
        const double m = tet_min_dihedral_deg(a, b, d, e);
        dihedral.add(m);
        if (m < 10.0) {
            ++q.below_10;
            int on_surface = 0;
            for (int k = 0; k < 4 && !surface.empty(); ++k) {
                const TriKey key(c[static_cast<std::size_t>((k + 1) % 4)],
                                 c[static_cast<std::size_t>((k + 2) % 4)],
                                 c[static_cast<std::size_t>((k + 3) % 4)]);
                on_surface += surface.count(key) ? 1 : 0;
            }
            if (on_surface >= 2) ++q.below_10_at_surface;
        }
        if (m < 20.0) ++q.below_20;
        if (m < 30.0) ++q.below_30;
        const double vol = signed_volume6(a, b, d, e) / 6.0;
        q.volume += vol;
        const int r = t < vm.tet_region.size() ? vm.tet_region[t] : kNoRegion;
        auto [it, first] = by_region.try_emplace(r);
        RegionVolume& rv = it->second;
        if (first) rv.min_dihedral_deg = m;
        rv.id = r;
        ++rv.tets;
        rv.volume += vol;
        rv.min_dihedral_deg = std::min(rv.min_dihedral_deg, m);
        rv.below_30 += m < 30.0 ? 1 : 0;
    }
    q.min_dihedral_deg = dihedral.finish();
    // Edges, normalised by the target spacing when known.
    q.normalised = target.size() == vm.points.size() && !target.empty();
    DistributionBuilder lengths(q.normalised ? std::numbers::sqrt2 / 2.0 : 0.0,
                                q.normalised ? std::numbers::sqrt2 : kInf, 0.0,
                                q.normalised ? 2.0 : 1.0, 20);
    // Each tet's edges with the position of its region in by_region, sorted by edge, then
    // region: an edge once for the mesh, once for each region holding it.
    std::map<int, std::uint32_t> region_pos;
    for (const auto& [rid, rv] : by_region)
        region_pos.emplace(rid, static_cast<std::uint32_t>(region_pos.size()));
    struct TetEdge {
        std::uint64_t key;
        std::uint32_t region;
        bool operator<(const TetEdge& o) const {
            return key != o.key ? key < o.key : region < o.region;
        }
        bool operator==(const TetEdge& o) const { return key == o.key && region == o.region; }
    };
    std::vector<TetEdge> edges;
    edges.reserve(vm.tets.size() * 6);
    for (std::size_t t = 0; t < vm.tets.size(); ++t) {
        const auto& c = vm.tets[t];
        const std::uint32_t r = region_pos[t < vm.tet_region.size() ? vm.tet_region[t] : kNoRegion];
        for (int i = 0; i < 4; ++i) {
            for (int j = i + 1; j < 4; ++j)
                edges.push_back(
                    {edge_key(c[static_cast<std::size_t>(i)], c[static_cast<std::size_t>(j)]), r});
        }
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    std::vector<std::size_t> region_edges(region_pos.size(), 0),
        region_in_band(region_pos.size(), 0);
    double longest = 0.0;
    std::vector<double> raw;
    raw.reserve(edges.size());
    for (std::size_t i = 0; i < edges.size(); ++i) {
        const std::uint64_t k = edges[i].key;
        const auto a = static_cast<std::size_t>(k >> 32),
                   b = static_cast<std::size_t>(k & 0xffffffffu);
        double l = (vm.points[a] - vm.points[b]).norm();
        if (q.normalised) {
            const double h = 0.5 * (target[a] + target[b]);
            l = h > 0.0 ? l / h : l;
        }
        ++region_edges[edges[i].region];
        if (q.normalised && l >= std::numbers::sqrt2 / 2.0 && l <= std::numbers::sqrt2)
            ++region_in_band[edges[i].region];
        if (i > 0 && edges[i - 1].key == k) continue;  // the mesh's edge, counted once
        longest = std::max(longest, l);
        raw.push_back(l);
    }
    for (auto& [rid, rv] : by_region) {
        rv.edges = region_edges[region_pos[rid]];
        rv.edges_in_band = region_in_band[region_pos[rid]];
    }
    if (!q.normalised) {
        lengths = DistributionBuilder(0.0, kInf, 0.0, longest > 0.0 ? longest : 1.0, 20);
    }
    for (double l : raw) lengths.add(l);
    q.edge_length = lengths.finish();
    // Regions, with the volume their patch sides enclose.
    std::map<int, std::map<int, bool>> sides;  // region -> patch -> front
    std::map<int, std::set<int>> both;
    for (const Region& r : model.regions) {
        for (const RegionSide& s : r.sides) {
            auto [it, inserted] = sides[r.id].emplace(s.patch, s.front);
            if (!inserted && it->second != s.front) both[r.id].insert(s.patch);
        }
    }
    std::map<int, double> enclosed;
    for (const Surface& s : model.surfaces) {
        for (auto f : s.mesh.faces()) {
            const int patch = s.mesh.property(s.prop.patch, f);
            std::array<Vec3, 3> p;
            int k = 0;
            for (auto v : s.mesh.fv_range(f)) p[static_cast<std::size_t>(k++)] = s.mesh.point(v);
            const double v6 = OpenMesh::dot(p[0], OpenMesh::cross(p[1], p[2]));
            for (auto& [rid, patches] : sides) {
                auto it = patches.find(patch);
                if (it == patches.end() || both[rid].count(patch)) continue;
                enclosed[rid] += (it->second ? -v6 : v6) / 6.0;
            }
        }
    }
    double total_enclosed = 0.0;
    bool all_known = !by_region.empty();
    for (auto& [rid, rv] : by_region) {
        for (const Region& r : model.regions) {
            if (r.id == rid) rv.name = r.name;
        }
        auto it = enclosed.find(rid);
        if (it != enclosed.end()) {
            rv.surface_volume = it->second;
            total_enclosed += it->second;
        } else {
            all_known = false;
        }
        q.regions.push_back(rv);
    }
    q.surface_volume = all_known ? total_enclosed : -1.0;
    q.validation = validate_volume(model, q.inverted);
    return q;
}

nlohmann::json to_json(const VolumeQuality& q) {
    nlohmann::json regions = nlohmann::json::array();
    for (const RegionVolume& r : q.regions) {
        nlohmann::json j = {{"id", r.id},
                            {"name", r.name},
                            {"tets", r.tets},
                            {"volume", r.volume},
                            {"min_dihedral_deg", r.min_dihedral_deg},
                            {"below_30_deg", r.below_30},
                            {"edges", r.edges}};
        if (q.normalised) {
            j["edges_in_band"] = r.edges_in_band;
            j["share_edges_in_band"] = r.edges ? double(r.edges_in_band) / double(r.edges) : 0.0;
        }
        if (r.surface_volume >= 0.0) j["surface_volume"] = r.surface_volume;
        regions.push_back(j);
    }
    const double n = q.tets ? double(q.tets) : 1.0;
    nlohmann::json j = {{"points", q.points},
                        {"tets", q.tets},
                        {"inverted", q.inverted},
                        {"min_dihedral_deg", to_json(q.min_dihedral_deg)},
                        {"below_10_deg", q.below_10},
                        {"below_10_deg_at_surface", q.below_10_at_surface},
                        {"below_20_deg", q.below_20},
                        {"below_30_deg", q.below_30},
                        {"share_below_30_deg", double(q.below_30) / n},
                        {"edge_length", to_json(q.edge_length)},
                        {"edge_length_normalised", q.normalised},
                        {"volume", q.volume},
                        {"regions", regions}};
    if (q.surface_volume >= 0.0) j["surface_volume"] = q.surface_volume;
    j["validation"] = to_json(q.validation);
    return j;
}

nlohmann::json to_json(const TetReport& r) {
    nlohmann::json check = {{"triangles", r.check.triangles},
                            {"open_edges", r.check.open_edges},
                            {"degenerate", r.check.degenerate},
                            {"self_intersecting_pairs", r.check.self_intersecting},
                            {"min_angle_deg", r.check.min_angle_deg},
                            {"below_warn_angle", r.check.below_warn_angle},
                            {"problems", r.check.problems},
                            {"warnings", r.check.warnings}};
    return {
        {"engine", r.engine},
        {"switches", r.switches},
        {"input_points", r.input_points},
        {"input_triangles", r.input_triangles},
        {"points", r.points},
        {"tets", r.tets},
        {"steiner_points", r.steiner_points},
        {"engine_runs", r.engine_runs},
        {"surface_triangles_missing", r.surface_triangles_missing},
        {"dropped_tets", r.dropped_tets},
        {"components", r.components},
        {"check", check},
        {"warnings", r.warnings},
        {"optimise",
         r.optimised ? nlohmann::json{{"flips_23", r.optimise.flips_23},
                                      {"flips_32", r.optimise.flips_32},
                                      {"flips_other", r.optimise.flips_other},
                                      {"moves", r.optimise.moves},
                                      {"insertions", r.optimise.insertions},
                                      {"cavity_insertions", r.optimise.cavity_insertions},
                                      {"splits", r.optimise.splits},
                                      {"collapses", r.optimise.collapses},
                                      {"removals", r.optimise.removals},
                                      {"edges_in_band_before", r.optimise.in_band_before},
                                      {"edges_in_band_after", r.optimise.in_band_after},
                                      {"min_dihedral_before_deg", r.optimise.min_dihedral_before},
                                      {"min_dihedral_after_deg", r.optimise.min_dihedral_after},
                                      {"below_30_before", r.optimise.below_target_before},
                                      {"below_30_after", r.optimise.below_target_after}}
                     : nlohmann::json()},
        {"quality", to_json(r.quality)},
        {"seconds",
         {{"check", r.seconds_check},
          {"engine", r.seconds_engine},
          {"label", r.seconds_label},
          {"optimise", r.seconds_optimise},
          {"total", r.seconds_total}}}};
}

// ---------------------------------------------------------------------------------------------
// Driver

TetReport tetrahedralize(Model& model,
                         const TetParams& params,
                         const SizingField* sizing,
                         const std::function<void(const std::string&)>& progress) {
    validate(params);
    const auto t0 = Clock::now();
    auto say = [&](const std::string& s) {
        if (progress) progress(s);
    };
    TetReport rep;
    rep.engine = params.engine;
    model.assign_face_regions();
    if (params.check_input) {
        say("checking the surface");
        rep.check = check_surface_for_volume(model, params);
        if (!rep.check.problems.empty()) {
            std::string msg = "the surface cannot be filled with tetrahedra:";
            for (const std::string& p : rep.check.problems) msg += "\n  " + p;
            throw InvalidInput(msg);
        }
        for (const std::string& w : rep.check.warnings) rep.warnings.push_back(w);
    }
    rep.seconds_check = seconds_since(t0);
    // Refining for quality next to near-degenerate surface triangles makes the engine insert
    // points without end (or trip its assertions): the regions they bound get the constrained
    // tetrahedralisation alone (TetGen region by region), or the whole model does (below), with
    // the advice to remesh the surface.
    TetParams run_params = params;
    const bool bad_surface =
        rep.check.below_warn_angle > 0 && params.radius_edge > 0.0 && !params.refine_bad_surface;

    // The PLC over the model's numbered nodes.
    const NodeNumbering nodes = number_nodes(model);
    const std::vector<FlatTriangle> tris = flatten(model, nodes);
    if (tris.empty()) throw InvalidInput("the model has no surface triangle");
    PlcInput plc;
    plc.points = nodes.points;
    plc.triangles.reserve(tris.size());
    plc.triangle_marker.reserve(tris.size());
    for (const FlatTriangle& t : tris) {
        plc.triangles.push_back(t.v);
        plc.triangle_marker.push_back(t.surface);
    }
    if (run_params.sizing) {
        // Surface nodes: the mean length of their edges; or the volume spacing when every edge
        // of the node is within [1/sqrt(2), sqrt(2)] of it (a surface remeshed at that spacing,
        // whose edges scatter around it: their mean would make the volume finer than asked).
        std::vector<double> sum(plc.points.size(), 0.0), shortest(plc.points.size(), kInf),
            longest(plc.points.size(), 0.0);
        std::vector<int> count(plc.points.size(), 0);
        for (const FlatTriangle& t : tris) {
            for (int k = 0; k < 3; ++k) {
                const auto a = static_cast<std::size_t>(t.v[static_cast<std::size_t>(k)]);
                const auto b = static_cast<std::size_t>(t.v[static_cast<std::size_t>((k + 1) % 3)]);
                const double l = (plc.points[a] - plc.points[b]).norm();
                for (const std::size_t v : {a, b}) {
                    sum[v] += l;
                    ++count[v];
                    shortest[v] = std::min(shortest[v], l);
                    longest[v] = std::max(longest[v], l);
                }
            }
        }
        plc.point_spacing.resize(plc.points.size());
        for (std::size_t i = 0; i < sum.size(); ++i) {
            plc.point_spacing[i] = count[i] ? sum[i] / count[i] : kInf;
            if (sizing && count[i]) {
                const double h = sizing->volume_at(plc.points[i]);
                if (shortest[i] >= h / std::numbers::sqrt2 &&
                    longest[i] <= h * std::numbers::sqrt2) {
                    plc.point_spacing[i] = h;
                }
            }
        }
        if (sizing) {
            plc.volume_spacing = [sizing](const Vec3& p) { return sizing->volume_at(p); };
            plc.volume_spacing_varies = sizing->volume_varies();
        }
    }
    plc.triangle_patch.reserve(tris.size());
    for (const FlatTriangle& t : tris) plc.triangle_patch.push_back(t.patch);
    std::map<int, int> claimed;  // patch -> bit 1 front, 2 back: the sides some region holds
    for (const Region& r : model.regions) {
        for (const RegionSide& side : r.sides) claimed[side.patch] |= side.front ? 1 : 2;
        if (r.is_universe) continue;
        std::map<int, int> sides;  // patch -> bit 1 front, 2 back
        for (const RegionSide& side : r.sides) sides[side.patch] |= side.front ? 1 : 2;
        PlcInput::Volume v;
        v.region = r.id;
        for (const auto& [patch, bits] : sides) {
            (bits == 3 ? v.inside : v.boundary).push_back(patch);
            if (bits != 3) v.boundary_front.push_back(bits == 1 ? 1 : 0);
        }
        plc.volumes.push_back(std::move(v));
    }
    plc.volumes_cover = !plc.volumes.empty();
    for (const int patch : plc.triangle_patch) {
        const auto it = claimed.find(patch);
        if (it == claimed.end() || it->second != 3) plc.volumes_cover = false;
    }
    // Near-degenerate surface triangles: the regions on their sides are not refined; where
    // the engine cannot mesh region by region, or every region has such a triangle, no region
    // is.
    std::vector<int> plain_regions;
    if (bad_surface) {
        std::set<int> bad_patches;
        for (std::size_t t = 0; t < plc.triangles.size(); ++t) {
            const auto& q = plc.triangles[t];
            const auto ang = triangle_angles_deg(plc.points[static_cast<std::size_t>(q[0])],
                                                 plc.points[static_cast<std::size_t>(q[1])],
                                                 plc.points[static_cast<std::size_t>(q[2])]);
            if (std::min({ang[0], ang[1], ang[2]}) < params.warn_angle_deg) {
                bad_patches.insert(plc.triangle_patch[t]);
            }
        }
        std::vector<std::string> names;
        for (PlcInput::Volume& v : plc.volumes) {
            for (const std::vector<int>* list : {&v.boundary, &v.inside}) {
                for (const int patch : *list) v.refine = v.refine && !bad_patches.count(patch);
            }
            if (!v.refine) {
                plain_regions.push_back(v.region);
                for (const Region& r : model.regions) {
                    if (r.id == v.region) names.push_back(r.name);
                }
            }
        }
        const bool by_region = params.engine == "tetgen" && params.engine_regions &&
                               plc.volumes_cover && plc.volumes.size() > 1 &&
                               plain_regions.size() < plc.volumes.size();
        const std::string why = "the surface has triangles with angles below " +
                                std::to_string(params.warn_angle_deg) +
                                " deg, which a quality mesh cannot keep";
        if (by_region) {
            std::string list;
            for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
            rep.warnings.push_back(
                "quality refinement and sizing are off in the regions beside surface triangles "
                "with angles below " +
                std::to_string(params.warn_angle_deg) + " deg (" + list +
                "), which a quality mesh cannot keep; " +
                std::to_string(plc.volumes.size() - names.size()) + " of " +
                std::to_string(plc.volumes.size()) +
                " regions are refined: remesh the surface (gm-remesh) first, or pass "
                "--refine-bad-surface to refine them all");
        } else {
            run_params.radius_edge = 0.0;
            run_params.sizing = false;
            plc.point_spacing.clear();
            plc.volume_spacing = {};
            plc.volume_spacing_varies = false;
            for (PlcInput::Volume& v : plc.volumes) v.refine = true;
            plain_regions.clear();
            rep.warnings.push_back("quality refinement and sizing are off because " + why +
                                   ": remesh the surface (gm-remesh) first, or pass "
                                   "--refine-bad-surface to refine anyway");
        }
    }
    rep.input_points = plc.points.size();
    rep.input_triangles = plc.triangles.size();
    rep.switches = run_params.engine == "tetgen" ? tetgen_switches(run_params, run_params.sizing)
                                                 : "Mesh.Algorithm3D=10 General.NumThreads=" +
                                                       std::to_string(run_params.threads);

    say("running " + params.engine + " (" + rep.switches + ") on " +
        std::to_string(plc.triangles.size()) + " triangles");
    const auto t1 = Clock::now();
    const std::unique_ptr<TetEngine> engine = make_engine(params.engine);
    EngineResult res;
    try {
        res = engine->run(plc, run_params);
    } catch (const AlgorithmFailure& e) {
        std::string msg = e.what();
        if (!rep.check.warnings.empty()) {
            msg += "\nwhat the surface check found:";
            for (const std::string& w : rep.check.warnings) msg += "\n  " + w;
        }
        throw AlgorithmFailure(msg);
    }
    rep.seconds_engine = seconds_since(t1);
    rep.engine_runs = res.runs;
    for (const std::string& w : res.warnings) rep.warnings.push_back(w);
    const auto t2 = Clock::now();

    const std::size_t nt = res.tets.size();
    if (nt == 0) {
        std::string msg =
            "the engine made no tetrahedron inside the surface: it does not enclose a volume";
        for (const std::string& w : rep.check.warnings) msg += "\n  " + w;
        throw AlgorithmFailure(msg);
    }
    // Neighbours: from the engine when given (opposite corner k), else from face matching.
    std::unordered_map<TriKey, int, TriKeyHash> surface_face;
    surface_face.reserve(tris.size() * 2);
    for (std::size_t i = 0; i < tris.size(); ++i) {
        surface_face.emplace(TriKey(tris[i].v[0], tris[i].v[1], tris[i].v[2]), static_cast<int>(i));
    }
    std::vector<std::array<int, 4>> nb;
    bool engine_neighbours = res.neighbours.size() == nt;
    if (engine_neighbours) {
        // Check the convention: neighbour k shares the face opposite corner k.
        for (std::size_t t = 0; t < nt && engine_neighbours; ++t) {
            for (int k = 0; k < 4; ++k) {
                const int n = res.neighbours[t][static_cast<std::size_t>(k)];
                if (n < -1 || n >= static_cast<int>(nt)) {
                    engine_neighbours = false;
                    break;
                }
                if (n < 0) continue;
                const auto& other = res.tets[static_cast<std::size_t>(n)];
                for (int j = 1; j < 4; ++j) {
                    const int v = res.tets[t][static_cast<std::size_t>((k + j) % 4)];
                    if (std::find(other.begin(), other.end(), v) == other.end()) {
                        engine_neighbours = false;
                    }
                }
            }
        }
    }
    if (engine_neighbours) {
        nb = std::move(res.neighbours);
    } else {
        nb.assign(nt, {-1, -1, -1, -1});
        std::unordered_map<TriKey, int, TriKeyHash> open;
        open.reserve(nt * 2);
        for (std::size_t t = 0; t < nt; ++t) {
            for (int k = 0; k < 4; ++k) {
                const TriKey key = face_opposite(res.tets[t], k);
                auto [it, inserted] =
                    open.emplace(key, static_cast<int>(t * 4 + static_cast<std::size_t>(k)));
                if (!inserted) {
                    const int other = it->second;
                    nb[t][static_cast<std::size_t>(k)] = other / 4;
                    nb[static_cast<std::size_t>(other / 4)][static_cast<std::size_t>(other % 4)] =
                        static_cast<int>(t);
                    open.erase(it);
                }
            }
        }
    }
    // The input points must come back first and unchanged.
    if (res.points.size() < plc.points.size()) {
        throw AlgorithmFailure("the engine returned fewer points than it was given");
    }
    for (std::size_t i = 0; i < plc.points.size(); ++i) {
        if (res.points[i] != plc.points[i]) {
            throw AlgorithmFailure("the engine moved input point " + std::to_string(i) + " at " +
                                   format_point(plc.points[i]));
        }
    }
    // Positive orientation (exact), as C3D4 and VTK expect.
    for (std::size_t t = 0; t < nt; ++t) {
        auto& c = res.tets[t];
        const int o = orientation(
            res.points[static_cast<std::size_t>(c[0])], res.points[static_cast<std::size_t>(c[1])],
            res.points[static_cast<std::size_t>(c[2])], res.points[static_cast<std::size_t>(c[3])]);
        if (o < 0) {
            std::swap(c[0], c[1]);
            std::swap(nb[t][0], nb[t][1]);
        }
    }
    // Components of tets between surface triangles, and the region each lies in.
    std::vector<int> comp(nt, -1);
    std::vector<std::map<int, std::size_t>> votes;
    std::vector<std::set<std::pair<int, bool>>> comp_sides;
    std::vector<char> seen_face(tris.size() * 2, 0);  // (triangle, side) met by a tet
    int ncomp = 0;
    std::vector<int> stack;
    for (std::size_t seed = 0; seed < nt; ++seed) {
        if (comp[seed] >= 0) continue;
        const int cid = ncomp++;
        votes.emplace_back();
        comp_sides.emplace_back();
        comp[seed] = cid;
        stack.assign(1, static_cast<int>(seed));
        while (!stack.empty()) {
            const auto t = static_cast<std::size_t>(stack.back());
            stack.pop_back();
            const auto& c = res.tets[t];
            for (int k = 0; k < 4; ++k) {
                const TriKey key = face_opposite(c, k);
                auto it = surface_face.find(key);
                if (it != surface_face.end()) {
                    const FlatTriangle& tri = tris[static_cast<std::size_t>(it->second)];
                    const Vec3& opposite =
                        res.points[static_cast<std::size_t>(c[static_cast<std::size_t>(k)])];
                    const int o =
                        orientation(plc.points[static_cast<std::size_t>(tri.v[0])],
                                    plc.points[static_cast<std::size_t>(tri.v[1])],
                                    plc.points[static_cast<std::size_t>(tri.v[2])], opposite);
                    const bool front = o > 0;  // on the side the normal points to
                    seen_face[static_cast<std::size_t>(it->second) * 2 + (front ? 0 : 1)] = 1;
                    const int region = tri.region[front ? 0 : 1];
                    if (region != kNoRegion) ++votes[static_cast<std::size_t>(cid)][region];
                    comp_sides[static_cast<std::size_t>(cid)].emplace(tri.patch, front);
                    continue;
                }
                const int n = nb[t][static_cast<std::size_t>(k)];
                if (n >= 0 && comp[static_cast<std::size_t>(n)] < 0) {
                    comp[static_cast<std::size_t>(n)] = cid;
                    stack.push_back(n);
                }
            }
        }
    }
    rep.components = static_cast<std::size_t>(ncomp);
    // Every surface triangle must be a face of the mesh.
    for (std::size_t i = 0; i < tris.size(); ++i) {
        if (!seen_face[2 * i] && !seen_face[2 * i + 1]) ++rep.surface_triangles_missing;
    }
    if (rep.surface_triangles_missing > 0) {
        std::size_t i = 0;
        while (seen_face[2 * i] || seen_face[2 * i + 1]) ++i;
        const FlatTriangle& t = tris[i];
        throw AlgorithmFailure(std::to_string(rep.surface_triangles_missing) +
                               " surface triangles are not faces of the tetrahedral mesh, e.g. "
                               "surface '" +
                               model.surfaces[static_cast<std::size_t>(t.surface)].name +
                               "' triangle " + std::to_string(t.face.idx()));
    }
    // Region of each component.
    std::map<int, const Region*> region_by_id;
    for (const Region& r : model.regions) region_by_id[r.id] = &r;
    const bool have_regions = !model.regions.empty();
    int next_region = 0;
    for (const Region& r : model.regions) next_region = std::max(next_region, r.id + 1);
    std::vector<int> comp_region(static_cast<std::size_t>(ncomp), kNoRegion);
    std::vector<std::size_t> comp_size(static_cast<std::size_t>(ncomp), 0);
    for (int c : comp) ++comp_size[static_cast<std::size_t>(c)];
    std::vector<Region> new_regions;
    for (int c = 0; c < ncomp; ++c) {
        const auto& v = votes[static_cast<std::size_t>(c)];
        int best = kNoRegion;
        std::size_t best_votes = 0;
        for (const auto& [rid, n] : v) {
            if (n > best_votes) {
                best = rid;
                best_votes = n;
            }
        }
        if (v.size() > 1) {
            std::string names;
            for (const auto& [rid, n] : v) {
                names += (names.empty() ? "" : ", ") +
                         (region_by_id.count(rid) ? region_by_id[rid]->name : std::to_string(rid)) +
                         " (" + std::to_string(n) + ")";
            }
            rep.warnings.push_back("a volume of " +
                                   std::to_string(comp_size[static_cast<std::size_t>(c)]) +
                                   " tets is bounded by the sides of several regions: " + names +
                                   "; it is given the first");
        }
        if (best == kNoRegion) {
            Region r;
            r.id = next_region++;
            r.name = (have_regions ? "unlabelled_" : "region_") + std::to_string(r.id);
            for (const auto& [patch, front] : comp_sides[static_cast<std::size_t>(c)])
                r.sides.push_back(RegionSide{patch, front});
            if (have_regions) {
                rep.warnings.push_back(
                    "a volume of " + std::to_string(comp_size[static_cast<std::size_t>(c)]) +
                    " tets is bounded by no region side; it becomes region '" + r.name + "'");
            }
            best = r.id;
            new_regions.push_back(std::move(r));
        }
        comp_region[static_cast<std::size_t>(c)] = best;
    }
    for (Region& r : new_regions) model.regions.push_back(std::move(r));
    for (const Region& r : model.regions) region_by_id[r.id] = &r;
    // Keep the tets of real regions; drop the universe.
    VolumeMesh vm;
    vm.materials = std::move(model.volume.materials);
    vm.points = std::move(res.points);
    vm.surface_points = plc.points.size();
    std::vector<double> target = std::move(res.point_spacing);
    vm.tets.reserve(nt);
    vm.tet_region.reserve(nt);
    for (std::size_t t = 0; t < nt; ++t) {
        const int r = comp_region[static_cast<std::size_t>(comp[t])];
        if (region_by_id[r]->is_universe) {
            ++rep.dropped_tets;
            continue;
        }
        vm.tets.push_back(res.tets[t]);
        vm.tet_region.push_back(r);
    }
    if (rep.dropped_tets > 0) {
        rep.warnings.push_back(std::to_string(rep.dropped_tets) +
                               " tets lie outside the model (universe side) and were dropped");
    }
    if (vm.tets.empty()) {
        throw AlgorithmFailure("every tetrahedron lies outside the model's regions");
    }
    // The target spacing at every point, when the engine does not say: the surface nodes'
    // spacing graded over the mesh edges, capped by the volume spacing.
    const bool partly =
        target.size() == vm.points.size() &&
        std::any_of(target.begin(), target.end(), [](double h) { return std::isnan(h); });
    if ((target.size() != vm.points.size() || partly) && !plc.point_spacing.empty()) {
        static_assert(sizeof(Vec3) == 3 * sizeof(double));
        // All of it, or where the engine's runs left it unknown (unrefined regions).
        std::vector<double> graded = detail::graded_spacing(
            vm.points.data()->data(), vm.points.size(), vm.tets.data()->data(), vm.tets.size(), plc,
            run_params.gradation);
        if (partly) {
            for (std::size_t i = 0; i < target.size(); ++i) {
                if (std::isnan(target[i])) target[i] = graded[i];
            }
        } else {
            target = std::move(graded);
        }
    } else if (plc.volume_spacing_varies && target.size() == vm.points.size()) {
        // The engine's target interpolates the surface nodes' and misses what sources or a
        // background ask inside the volume: the optimiser's adaptation and the report's share
        // in band go by the field asked at every point.
        for (std::size_t i = 0; i < target.size(); ++i) {
            target[i] = std::min(target[i], plc.volume_spacing(vm.points[i]));
        }
    }
    rep.seconds_label = seconds_since(t2);
    if (params.optimise) {
        say("removing slivers");
        const auto t3 = Clock::now();
        TetOptimiseParams op;
        op.passes = params.optimise_passes;
        op.threads = params.optimise_threads;
        // Next to near-degenerate surface triangles, inserting points does not end well either
        // (as the engine's refinement): flips and smoothing only.
        op.insertion =
            (run_params.radius_edge > 0.0 || params.radius_edge == 0.0) && !res.unrefined;
        op.cavities = op.insertion;
        op.sizing = params.adapt_sizes && run_params.sizing && !res.unrefined;
        // New points get the mean target of their edge's ends; removed ones take theirs along.
        const bool have_target = target.size() == vm.points.size();
        if (have_target) {
            // A point the grading did not reach (none in a connected mesh) takes the largest
            // target.
            double largest = 0.0;
            for (double h : target) {
                if (std::isfinite(h)) largest = std::max(largest, h);
            }
            for (double& h : target) {
                if (!(h > 0.0 && std::isfinite(h))) h = largest > 0.0 ? largest : 1.0;
            }
        }
        rep.optimise = optimise_tets(vm, plc.triangles, op, {}, have_target ? &target : nullptr,
                                     plain_regions);
        rep.optimised = true;
        rep.seconds_optimise = seconds_since(t3);
    }
    rep.points = vm.points.size();
    rep.tets = vm.tets.size();
    rep.steiner_points = vm.points.size() - plc.points.size();
    model.volume = std::move(vm);
    say("measuring quality");
    rep.quality = measure_volume(model, target);
    rep.seconds_total = seconds_since(t0);
    return rep;
}

}  // namespace geomesh

#pragma once
/// \file tet.h
/// Volume meshing (paper sec. 5): the closed, conforming surface model is filled with
/// tetrahedra that keep every surface triangle, one labelled region per geological layer.
///
/// The Delaunay engine sits behind `TetEngine`; the TetGen library (constrained Delaunay,
/// exact predicates) is the one engine so far. An engine runs in a child process, so that an
/// internal assertion of the library cannot take the caller down: it becomes an
/// AlgorithmFailure naming the defect. Before the engine runs, the surface is checked (closed
/// regions, no degenerate triangle, no self-intersection), so that most defects get a message
/// that says where the surface is at fault rather than the engine's.
///
/// Regions are found without seed points: the tetrahedra are split into the components that
/// surface triangles separate, and each component takes the region that its bounding triangles
/// name on the side it lies on (exact orientation tests).

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "geomesh/core/model.h"
#include "geomesh/params.h"
#include "geomesh/quality.h"
#include "geomesh/sizing.h"
#include "geomesh/tet_optimise.h"

namespace geomesh {

struct TetParams {
    std::string engine = "tetgen";    ///< "tetgen" or "hxt" (Gmsh's parallel Delaunay)
    int threads = 1;                  ///< threads of the hxt engine
    bool engine_regions = true;       ///< tetgen: each region in a process of its own, where the
                                      ///< regions cover the model (the same mesh for any number
                                      ///< of processes at a time)
    int engine_processes = 0;         ///< tetgen: regions meshed at a time; 0: one per core
    double radius_edge = 1.4;         ///< -q radius-edge ratio bound (> 1.0); 0 = no
                                      ///< refinement for quality
    double min_dihedral_deg = 15.0;   ///< TetGen -q dihedral bound [deg], 0..70
    int optimise_level = 3;           ///< TetGen -O level 0..10 (flips and smoothing)
    bool sizing = true;               ///< refine to the spacing: the surface nodes' local edge
                                      ///< length, interpolated, with sources/background/spacing
    double gradation = 0.15;          ///< interior spacing growth per unit length from the surface
    double max_tets = 2.0e7;          ///< refuse to grow beyond this many tetrahedra
    double timeout_s = 1800.0;        ///< the engine is stopped after this many seconds
    bool check_input = true;          ///< check the surface before meshing
    bool optimise = true;             ///< own sliver removal after the engine (flips, smoothing)
    int optimise_passes = 6;          ///< sweeps of the sliver removal
    int optimise_threads = 0;         ///< threads of the optimiser (a region each); 0: per core
    bool adapt_sizes = true;          ///< with sizing: split long and collapse short interior
                                      ///< edges after the engine (TetOptimiseParams::sizing)
    double warn_angle_deg = 1.0;      ///< triangles with a smaller angle are reported, and turn
                                      ///< quality refinement off (see refine_bad_surface)
    bool refine_bad_surface = false;  ///< refine for quality even next to such triangles
};
void validate(const TetParams& params);
const std::vector<ParamField<TetParams>>& tet_fields();
nlohmann::ordered_json to_json(const TetParams& p);

/// What the input check found (also part of the report).
struct SurfaceCheck {
    std::size_t triangles = 0;
    std::size_t open_edges = 0;  ///< model edges with one triangle (fault tips and the like)
    std::size_t degenerate = 0;  ///< exactly collinear triangles
    std::size_t self_intersecting = 0;
    double min_angle_deg = 0.0;         ///< smallest triangle angle
    std::size_t below_warn_angle = 0;   ///< triangles with an angle below TetParams::warn_angle_deg
    std::vector<std::string> problems;  ///< fatal, each naming surface, element and location
    std::vector<std::string> warnings;
};

/// Checks that the model can be filled: regions closed (every region's boundary, oriented out
/// of it, uses every edge as often in one direction as in the other), no degenerate triangle, no
/// self-intersection (exact). Fatal findings go to `problems`.
SurfaceCheck check_surface_for_volume(const Model& model, const TetParams& params);

/// Volume quality (sec. 6.4).
struct RegionVolume {
    int id = 0;
    std::string name;
    std::size_t tets = 0;
    double volume = 0.0;            ///< sum of the region's tetrahedra
    double surface_volume = -1.0;   ///< enclosed by the region's patch sides; < 0 when unknown
    double min_dihedral_deg = 0.0;  ///< of the region's tets
    std::size_t below_30 = 0;       ///< tets below 30 deg
    /// Edges of the region's tets (an edge on the region's boundary counts in each region
    /// holding it), and of those within [1/sqrt(2), sqrt(2)] of the target spacing when the
    /// edge lengths are normalised (else 0).
    std::size_t edges = 0, edges_in_band = 0;
};
/// The checks a simulator makes before it runs (issue 19): what PyLith, SeisSol, GEOS and others
/// refuse or solve badly.
struct VolumeValidation {
    /// Aspect ratio R / (3 r) (circumradius over three times the inradius: 1 for the regular
    /// tet). PyLith asks below 4 for quasi-static and below 2 for dynamic runs.
    Distribution aspect_ratio;
    std::size_t aspect_above_2 = 0, aspect_above_4 = 0;
    double min_inradius = 0.0;
    /// Tets with all four corners on one fault (PyLith: "ambiguous fault surface"), and where.
    std::size_t on_one_fault = 0;
    std::vector<std::string> on_one_fault_examples;
    /// Tet faces with no tet on the other side that are no surface triangle (an unlabelled
    /// boundary), and faces held by more than two tets (not a conforming mesh). -1: not checked
    /// (the volume does not share the surface's numbering).
    long long untagged_boundary_faces = -1;
    std::size_t overshared_faces = 0;
    std::size_t tets_without_region = 0;    ///< region id that no region of the model has
    std::size_t faces_in_two_surfaces = 0;  ///< a triangle of two surfaces: in two groups
    std::string units, crs;                 ///< as the model states them ("" = not stated)
    bool z_positive_down = false;
    /// No inverted tet, no tet on one fault, every face with a neighbour or a surface, every
    /// face in at most two tets, every tet in a known region, every triangle in one surface.
    bool ok = false;
};

struct VolumeQuality {
    std::size_t points = 0, tets = 0;
    std::size_t inverted = 0;       ///< tets with non-positive orientation (exact)
    Distribution min_dihedral_deg;  ///< band [30, 180]
    std::size_t below_10 = 0, below_20 = 0, below_30 = 0;
    std::size_t below_10_at_surface = 0;  ///< of below_10: with two faces on the surface, so that
                                          ///< the kept surface forces the angle
    Distribution edge_length;             ///< normalised by the target spacing when known, band
                                          ///< [1/sqrt(2), sqrt(2)]
    bool normalised = false;
    std::vector<RegionVolume> regions;
    double volume = 0.0;           ///< all tets
    double surface_volume = -1.0;  ///< sum of the regions' enclosed volumes; < 0 when unknown
    VolumeValidation validation;
};
/// Measures `model.volume`; `target` (one spacing per volume point, may be empty) normalises the
/// edge lengths.
VolumeQuality measure_volume(const Model& model, const std::vector<double>& target = {});
nlohmann::json to_json(const VolumeQuality& q);
/// The simulator checks of `model.volume` (measure_volume calls it); `inverted` as counted there.
VolumeValidation validate_volume(const Model& model, std::size_t inverted);
nlohmann::json to_json(const VolumeValidation& v);

/// What the engine is given: the surface triangles over the model's numbered nodes.
struct PlcInput {
    std::vector<Vec3> points;                   ///< the model's nodes (NodeNumbering order)
    std::vector<std::array<int, 3>> triangles;  ///< every surface triangle
    std::vector<int> triangle_marker;           ///< surface index of each triangle
    std::vector<double> point_spacing;          ///< target spacing at each point (may be empty)
    /// Target spacing in the volume (+inf where the surface spacing alone decides); empty
    /// function = none.
    std::function<double(const Vec3&)> volume_spacing;
    /// Whether volume_spacing varies inside the volume (sources, a background), so that the
    /// engine must refine to it there and not only where the surface nodes carry it.
    bool volume_spacing_varies = false;
    /// Patches and regions, for engines that mesh region by region (HXT): the patch of each
    /// triangle, and per region the patches bounding it once and those inside it (both sides).
    std::vector<int> triangle_patch;
    struct Volume {
        int region = 0;
        std::vector<int> boundary, inside;
        std::vector<char> boundary_front;  ///< per boundary patch: the region on its front
        /// Quality refinement and sizing, when TetGen meshes region by region (off next to
        /// near-degenerate surface triangles).
        bool refine = true;
    };
    std::vector<Volume> volumes;
    /// Whether every side of every patch belongs to one of `volumes` or to the universe, so
    /// that meshing the volumes one by one misses no closed volume and no surface.
    bool volumes_cover = false;
};
struct EngineResult {
    std::vector<Vec3> points;  ///< the input points first, in order, then Steiner points
    std::vector<std::array<int, 4>> tets;
    std::vector<std::array<int, 4>> neighbours;  ///< across the face opposite corner k; -1 none
    std::vector<double> point_spacing;           ///< target at each point, when known
    std::string log;                             ///< what the engine printed
    std::size_t runs = 1;                        ///< engine runs (one per region, or 1)
    std::vector<std::string> warnings;           ///< for the report (e.g. a fallback)
    /// No region was refined: a fallback to the whole model at once, which a region that must
    /// not be refined (PlcInput::Volume::refine) keeps from refining.
    bool unrefined = false;
};

class TetEngine {
public:
    virtual ~TetEngine() = default;
    virtual std::string name() const = 0;
    /// Meshes the PLC; \throws AlgorithmFailure with the engine's diagnostic.
    virtual EngineResult run(const PlcInput& in, const TetParams& params) const = 0;
};
std::unique_ptr<TetEngine> make_engine(const std::string& name);
/// TetGen's switches for `p` (with -m when `sized`), as the report and the bench state them.
std::string tetgen_switches(const TetParams& p, bool sized);

struct TetReport {
    SurfaceCheck check;
    std::string engine;
    std::string switches;  ///< the engine's command-line equivalent
    std::size_t input_points = 0, input_triangles = 0;
    std::size_t points = 0, tets = 0;
    std::size_t steiner_points = 0;
    std::size_t engine_runs = 0;  ///< one per region when meshed region by region, else 1
    std::size_t surface_triangles_missing = 0;  ///< input triangles that are not a tet face
    std::size_t dropped_tets = 0;               ///< outside the domain (universe)
    std::size_t components = 0;                 ///< tet components between surface triangles
    std::vector<std::string> warnings;
    bool optimised = false;
    TetOptimiseReport optimise;  ///< the own sliver removal, when run
    VolumeQuality quality;
    double seconds_check = 0.0, seconds_engine = 0.0, seconds_label = 0.0, seconds_optimise = 0.0,
           seconds_total = 0.0;
};
nlohmann::json to_json(const TetReport& r);

/// Fills the model's regions with tetrahedra (`model.volume`; its first points are the
/// model's nodes in NodeNumbering order). Without regions in the model, each connected volume
/// becomes a region. `sizing` (may be null) adds sources, a background mesh and a uniform
/// interior spacing. \throws InvalidInput when the surface check fails, AlgorithmFailure when the
/// engine fails or does not keep the surface.
TetReport tetrahedralize(Model& model,
                         const TetParams& params,
                         const SizingField* sizing = nullptr,
                         const std::function<void(const std::string&)>& progress = {});

/// Runs `job` in a child process with a time limit: what it writes to the FILE comes back as
/// `data`, what it prints on stdout/stderr as `log`. An abort, a signal, a non-zero exit or the
/// time limit are reported, never propagated.
struct IsolatedRun {
    bool ok = false;
    bool timed_out = false;
    int signal = 0;     ///< the signal that ended the child, 0 if none
    int exit_code = 0;  ///< the child's exit status
    std::string data, log;
    std::string describe() const;  ///< "killed by SIGABRT (an internal assertion)", ...
};
IsolatedRun run_isolated(const std::function<int(std::FILE*)>& job, double timeout_s);
/// The jobs, each in a child process of its own as run_isolated(), up to `at_once` at a time,
/// all forked from the calling thread; the runs in the jobs' order. `timeout_s` is the time limit
/// of them all, from the call: a child still running then is killed, a job not yet started is
/// not started (both come back timed out).
std::vector<IsolatedRun> run_isolated_all(const std::vector<std::function<int(std::FILE*)>>& jobs,
                                          double timeout_s,
                                          std::size_t at_once);

}  // namespace geomesh

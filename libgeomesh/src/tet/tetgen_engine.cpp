// The TetGen engine (TetGen 1.5 library, Debian's libtet1.5-dev): constrained Delaunay
// tetrahedralisation of the surface triangles with -pY (no Steiner point on the surface),
// quality refinement -q, optimisation -O, and sizing -m.
//
// TetGen runs in a child process (run_isolated): its assertions abort the process, and its
// errors are thrown as bare ints. Sizing takes two passes in the child: a first constrained
// tetrahedralisation without refinement, over whose edges the surface nodes' target spacing
// (their local edge length, capped by the volume's: sources, background, uniform spacing) is
// graded by a Dijkstra sweep; the second pass refines to it, TetGen interpolating it at the
// points it inserts. Where sources or a background make the volume's spacing vary inside the
// volume, TetGen also asks it of each tet it checks (tetunsuitable).
//
// Where the model's regions cover it (every side of every patch a region's or the outside's),
// each region is meshed in a run of its own, several at a time (run_by_region): the regions
// meet face to face since no run adds a point to the surface; the whole model at once
// otherwise, or when a region's run fails.

#define TETLIBRARY
#include <tetgen.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "engine_common.h"
#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/tet.h"

namespace geomesh {

namespace {

std::string format_number(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

void fill_plc(tetgenio& io, const PlcInput& in) {
    io.firstnumber = 0;
    io.numberofpoints = static_cast<int>(in.points.size());
    io.pointlist = new REAL[in.points.size() * 3];
    for (std::size_t i = 0; i < in.points.size(); ++i) {
        for (int k = 0; k < 3; ++k)
            io.pointlist[3 * i + static_cast<std::size_t>(k)] = in.points[i][k];
    }
    const std::size_t nt = in.triangles.size();
    io.numberoffacets = static_cast<int>(nt);
    io.facetlist = new tetgenio::facet[nt];
    io.facetmarkerlist = new int[nt];
    for (std::size_t t = 0; t < nt; ++t) {
        tetgenio::facet& f = io.facetlist[t];
        tetgenio::init(&f);
        f.numberofpolygons = 1;
        f.polygonlist = new tetgenio::polygon[1];
        tetgenio::init(&f.polygonlist[0]);
        f.polygonlist[0].numberofvertices = 3;
        f.polygonlist[0].vertexlist = new int[3];
        for (int k = 0; k < 3; ++k)
            f.polygonlist[0].vertexlist[k] = in.triangles[t][static_cast<std::size_t>(k)];
        io.facetmarkerlist[t] = t < in.triangle_marker.size() ? in.triangle_marker[t] + 1 : 1;
    }
}

// The volume's spacing for tetunsuitable, a plain function TetGen calls: set in the engine's
// child process, which runs one tetrahedralisation.
const std::function<double(const Vec3&)>* g_volume_spacing = nullptr;
double g_volume_scale = 1.0;

// A tet is refined where its circumradius exceeds the volume's spacing at its centroid (times
// the scale the metric gets): TetGen's own test for the metric at its corners (-m), asked of
// the field between them. TetGen gets only part of the way with it: under -m it refuses a new
// point closer than half the size its neighbours carry, and those sizes are interpolated from
// the surface nodes, not the field (a 40 m source in the 150 m demo box: 58 m edges by it from
// the engine, 85 m without this test); the size adaptation, whose target the field caps at
// every point, does the rest (41 m). With quality refinement off (-q dropped for a surface with
// near-degenerate triangles) TetGen refines for neither; the adaptation still does.
bool larger_than_volume_spacing(REAL* pa, REAL* pb, REAL* pc, REAL* pd, REAL*, REAL) {
    const Vec3 a(pa[0], pa[1], pa[2]), b(pb[0], pb[1], pb[2]), c(pc[0], pc[1], pc[2]),
        d(pd[0], pd[1], pd[2]);
    const Vec3 u = b - a, v = c - a, w = d - a;
    const double det = 2.0 * OpenMesh::dot(u, OpenMesh::cross(v, w));
    if (!(std::abs(det) > 0.0)) return false;  // flat: not for the size to judge
    const Vec3 centre = (u.sqrnorm() * OpenMesh::cross(v, w) + v.sqrnorm() * OpenMesh::cross(w, u) +
                         w.sqrnorm() * OpenMesh::cross(u, v)) /
                        det;
    const double h = (*g_volume_spacing)((a + b + c + d) / 4.0);
    return std::isfinite(h) && h > 0.0 && centre.norm() > g_volume_scale * h;
}

class TetGenEngine : public TetEngine {
public:
    std::string name() const override { return "tetgen"; }

    static std::string switches(const TetParams& p, bool refine, bool metric) {
        std::string s = "pYzn";
        if (refine && p.radius_edge > 0.0) {
            s += "q" + format_number(p.radius_edge) + "/" + format_number(p.min_dihedral_deg);
        }
        if (refine) {
            s += "O" + std::to_string(p.optimise_level) + "/7";
        }
        if (metric) s += "m";
        if (refine) {
            s += "S" + std::to_string(static_cast<long long>(p.max_tets / 5.0));
        }
        return s;
    }

    EngineResult run(const PlcInput& in, const TetParams& params) const override {
        if (params.engine_regions && in.volumes_cover && in.volumes.size() > 1) {
            // The time limit is the engine's, all runs together: a region's run stopped by it
            // ends the engine (the whole model at once would take longer still); after a run
            // that failed otherwise, the whole model gets the time that is left.
            const auto begin = std::chrono::steady_clock::now();
            std::string why;
            bool timed_out = false;
            if (std::optional<EngineResult> r = run_by_region(in, params, why, timed_out)) {
                return *r;
            }
            const double left =
                params.timeout_s -
                std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
            if (timed_out || left <= 0.0) {
                throw AlgorithmFailure("TetGen did not mesh the regions within the time limit (" +
                                       format_number(params.timeout_s) + " s; " + why + ")");
            }
            TetParams rest = params;
            rest.timeout_s = left;
            const bool plain = std::any_of(in.volumes.begin(), in.volumes.end(),
                                           [](const PlcInput::Volume& v) { return !v.refine; });
            if (plain) rest = unrefined(rest);
            EngineResult whole = run_whole(in, rest);
            whole.unrefined = plain;
            whole.warnings.push_back(
                "TetGen could not mesh the regions one by one (" + why +
                "); it meshed the whole model at once" +
                (plain ? std::string(", without quality refinement and sizing") : std::string()));
            return whole;
        }
        return run_whole(in, params);
    }

private:
    // The parameters without quality refinement and sizing.
    static TetParams unrefined(TetParams p) {
        p.radius_edge = 0.0;
        p.sizing = false;
        return p;
    }

    // One TetGen run on the whole PLC.
    static EngineResult run_whole(const PlcInput& in, const TetParams& params) {
        const Run run = prepare(in, params);
        return finish(run_isolated(run.job, params.timeout_s), run.switches);
    }

    // A TetGen run of `in` (which, with `params`, must outlive the job) to hand to
    // run_isolated(), and the switches its diagnostics name.
    struct Run {
        std::function<int(std::FILE*)> job;
        std::string switches;
    };
    static Run prepare(const PlcInput& in, const TetParams& params) {
        const bool sized = params.sizing && (!in.point_spacing.empty() || in.volume_spacing);
        const std::string final_switches = switches(params, true, sized);
        // TetGen's metric refinement leaves edges of about 1.2 times the metric on average
        // (measured on RING A1 at 300 m: 1.20, the demo box at 150 m: 1.17). When gm-tet's size
        // adaptation follows, TetGen is asked for 1/1.2 of the target, so that the adaptation
        // has the spread to correct, not the mean: a third of the splits and collapses.
        const double scale = params.optimise && params.adapt_sizes ? 0.83 : 1.0;
        auto job = [&in, &params, sized, scale, final_switches](std::FILE* out) -> int {
            tetgenio plc, pass1, result;
            fill_plc(plc, in);
            if (sized) {
                std::string s1 = switches(params, false, false) + "Q";
                // The surface nodes' spacing graded over a first, unrefined tetrahedralization
                // (a node's spacing no larger than a neighbour's plus the gradation times their
                // distance), given to TetGen at the nodes; TetGen interpolates it at each point
                // it inserts from the tet that holds it. That first mesh is not passed as
                // TetGen's background mesh: locating every new point in it (scoutpoint) took
                // most of the engine's time, 15.6 of 24.8 s on the Claudius example (3.5 s
                // without it, for 3% fewer tets), for edges in band within 0.15% of it on the
                // issue-18 surfaces.
                tetrahedralize(s1.data(), &plc, &pass1);
                const std::vector<double> h = detail::graded_spacing(
                    pass1.pointlist, static_cast<std::size_t>(pass1.numberofpoints),
                    pass1.tetrahedronlist, static_cast<std::size_t>(pass1.numberoftetrahedra), in,
                    params.gradation);
                plc.numberofpointmtrs = 1;
                plc.pointmtrlist = new REAL[in.points.size()];
                for (std::size_t i = 0; i < in.points.size(); ++i) {
                    plc.pointmtrlist[i] = scale * h[i];
                }
            }
            if (sized && in.volume_spacing_varies && in.volume_spacing) {
                g_volume_spacing = &in.volume_spacing;
                g_volume_scale = scale;
                plc.tetunsuitable = larger_than_volume_spacing;
            }
            std::string s2 = final_switches + "Q";
            tetrahedralize(s2.data(), &plc, &result);
            const std::uint64_t np = static_cast<std::uint64_t>(result.numberofpoints);
            const std::uint64_t nt = static_cast<std::uint64_t>(result.numberoftetrahedra);
            const std::uint64_t nm = result.numberofpointmtrs == 1 && result.pointmtrlist ? np : 0;
            const std::uint64_t nn = result.neighborlist ? nt : 0;
            for (std::uint64_t i = 0; i < nm; ++i) {
                result.pointmtrlist[i] /= scale;  // back to the target itself
            }
            if (result.numberofcorners != 4) {
                std::fprintf(stderr, "unexpected %d corners\n", result.numberofcorners);
                return 101;
            }
            detail::write_engine_result(out, result.pointlist, np, result.tetrahedronlist, nt,
                                        nn ? result.neighborlist : nullptr,
                                        nm ? result.pointmtrlist : nullptr);
            return 0;
        };
        return {job, final_switches};
    }

    // The engine result of a finished run, or AlgorithmFailure with what went wrong.
    static EngineResult finish(const IsolatedRun& run, const std::string& final_switches) {
        if (!run.ok) {
            std::string why = run.describe();
            if (!run.timed_out && run.signal == 0) {
                switch (run.exit_code) {
                    case 1:
                        why = "ran out of memory";
                        break;
                    case 2:
                        why = "met an internal error";
                        break;
                    case 3:
                        why = "found a self-intersection of the surface";
                        break;
                    case 4:
                        why = "found a very small input feature (nearly coincident points)";
                        break;
                    case 5:
                        why = "found two very close surface triangles";
                        break;
                    case 10:
                        why = "found an input error";
                        break;
                    default:
                        break;
                }
            }
            std::string tail = run.log;
            if (tail.size() > 2000) tail = "..." + tail.substr(tail.size() - 2000);
            throw AlgorithmFailure("TetGen (-" + final_switches + ") " + why +
                                   (tail.empty() ? std::string() : "; it said:\n" + tail));
        }
        EngineResult r = detail::read_engine_result(run.data);
        r.log = run.log;
        return r;
    }

    // Each region's PLC (the triangles of the patches bounding it and inside it, over its own
    // points) meshed in a process of its own, up to one per core at a time, the results put
    // together in the regions' order: the same mesh for any number of cores. With -Y no run
    // adds a point to the surface, so the regions' meshes meet face to face. A region whose
    // boundary encloses another (a lens) gets that one's inside meshed too: of the pieces of tets
    // that the PLC's triangles part, the run keeps those on the region's side of a bounding
    // patch. Empty (with `why`) when a run fails or keeps nothing; the caller then meshes the
    // whole model at once.
    static std::optional<EngineResult> run_by_region(const PlcInput& in,
                                                     const TetParams& params,
                                                     std::string& why,
                                                     bool& timed_out) {
        struct Part {
            PlcInput plc;
            std::vector<int> global;  // local point -> the model's point
            std::vector<int> side;    // per triangle: 1 region on the front, 0 back, -1 inside
            EngineResult result;
            std::string error;
        };
        std::vector<Part> parts(in.volumes.size());
        std::vector<int> local(in.points.size(), -1);
        for (std::size_t r = 0; r < in.volumes.size(); ++r) {
            const PlcInput::Volume& v = in.volumes[r];
            std::map<int, int> side_of;  // patch -> side
            for (std::size_t k = 0; k < v.boundary.size(); ++k)
                side_of[v.boundary[k]] = k < v.boundary_front.size() ? v.boundary_front[k] : 0;
            for (const int patch : v.inside) side_of[patch] = -1;
            Part& part = parts[r];
            PlcInput& sub = part.plc;
            sub.volume_spacing = in.volume_spacing;
            sub.volume_spacing_varies = in.volume_spacing_varies;
            std::fill(local.begin(), local.end(), -1);
            for (std::size_t t = 0; t < in.triangles.size(); ++t) {
                const auto it = side_of.find(in.triangle_patch[t]);
                if (it == side_of.end()) continue;
                std::array<int, 3> tri{};
                for (int k = 0; k < 3; ++k) {
                    const auto g =
                        static_cast<std::size_t>(in.triangles[t][static_cast<std::size_t>(k)]);
                    if (local[g] < 0) {
                        local[g] = static_cast<int>(part.global.size());
                        part.global.push_back(static_cast<int>(g));
                        sub.points.push_back(in.points[g]);
                        if (!in.point_spacing.empty())
                            sub.point_spacing.push_back(in.point_spacing[g]);
                    }
                    tri[static_cast<std::size_t>(k)] = local[g];
                }
                sub.triangles.push_back(tri);
                sub.triangle_marker.push_back(in.triangle_marker[t]);
                sub.triangle_patch.push_back(in.triangle_patch[t]);
                part.side.push_back(it->second);
            }
            if (sub.triangles.empty()) {
                why = "region " + std::to_string(v.region) + " has no triangle";
                return std::nullopt;
            }
        }
        // The largest first, up to one process per core at a time.
        std::vector<std::size_t> order(parts.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
            return parts[a].plc.triangles.size() > parts[b].plc.triangles.size();
        });
        const unsigned wanted = params.engine_processes > 0
                                    ? static_cast<unsigned>(params.engine_processes)
                                    : std::thread::hardware_concurrency();
        std::vector<Run> prepared;
        std::vector<std::function<int(std::FILE*)>> jobs;
        const detail::EngineFaults& faults = detail::engine_faults_for_tests();
        // Each run's parameters, which its job refers to: sized once, not to move.
        std::vector<TetParams> part_params;
        part_params.reserve(order.size());
        for (const std::size_t i : order) {
            part_params.push_back(in.volumes[i].refine ? params : unrefined(params));
            prepared.push_back(prepare(parts[i].plc, part_params.back()));
            jobs.push_back(prepared.back().job);
            const int k = static_cast<int>(jobs.size()) - 1;
            if (k == faults.abort_region_run) {
                jobs.back() = [](std::FILE*) -> int { std::abort(); };
            } else if (k == faults.hang_region_run) {
                jobs.back() = [](std::FILE*) -> int {
                    std::this_thread::sleep_for(std::chrono::hours(1));
                    return 0;
                };
            }
        }
        const std::vector<IsolatedRun> runs =
            run_isolated_all(jobs, params.timeout_s, std::clamp<unsigned>(wanted, 1, 64));
        for (std::size_t k = 0; k < order.size(); ++k) {
            Part& part = parts[order[k]];
            timed_out = timed_out || runs[k].timed_out;
            try {
                part.result = finish(runs[k], prepared[k].switches);
                keep_region_side(part.plc, part.side, part.result);
            } catch (const std::exception& e) {
                part.error = e.what();
            }
        }
        // Put together: the model's points, then each region's new points in turn.
        EngineResult out;
        out.runs = parts.size();
        out.points = in.points;
        // The target spacing from the runs that were sized; NaN at the points of the others
        // alone (an unrefined region's), for the caller to fill.
        const bool spacing = std::any_of(parts.begin(), parts.end(), [](const Part& p) {
            return !p.result.points.empty() &&
                   p.result.point_spacing.size() == p.result.points.size();
        });
        constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
        if (spacing) out.point_spacing.assign(in.points.size(), kUnknown);
        for (std::size_t r = 0; r < parts.size(); ++r) {
            Part& part = parts[r];
            if (!part.error.empty()) {
                why = "region " + std::to_string(in.volumes[r].region) + ": " + part.error;
                return std::nullopt;
            }
            if (part.result.tets.empty()) {
                why = "region " + std::to_string(in.volumes[r].region) + " kept no tet";
                return std::nullopt;
            }
            const std::size_t n_in = part.global.size();
            const EngineResult& res = part.result;
            if (res.points.size() < n_in) {
                why = "region " + std::to_string(in.volumes[r].region) + " lost input points";
                return std::nullopt;
            }
            const bool sized = spacing && res.point_spacing.size() == res.points.size();
            std::vector<int> to_global(res.points.size());
            for (std::size_t i = 0; i < res.points.size(); ++i) {
                if (i < n_in) {
                    const auto g = static_cast<std::size_t>(part.global[i]);
                    to_global[i] = static_cast<int>(g);
                    if (sized) {
                        double& h = out.point_spacing[g];
                        h = std::isnan(h) ? res.point_spacing[i]
                                          : std::min(h, res.point_spacing[i]);
                    }
                } else {
                    to_global[i] = static_cast<int>(out.points.size());
                    out.points.push_back(res.points[i]);
                    if (spacing)
                        out.point_spacing.push_back(sized ? res.point_spacing[i] : kUnknown);
                }
            }
            // Neighbours within the region; none across its boundary (a triangle, where the
            // labelling stops anyway).
            const int offset = static_cast<int>(out.tets.size());
            for (std::size_t t = 0; t < res.tets.size(); ++t) {
                const auto& c = res.tets[t];
                out.tets.push_back({to_global[static_cast<std::size_t>(c[0])],
                                    to_global[static_cast<std::size_t>(c[1])],
                                    to_global[static_cast<std::size_t>(c[2])],
                                    to_global[static_cast<std::size_t>(c[3])]});
                std::array<int, 4> nb = res.neighbours[t];
                for (int& n : nb) n = n >= 0 ? n + offset : -1;
                out.neighbours.push_back(nb);
            }
            out.log += "region " + std::to_string(in.volumes[r].region) + ":\n" + res.log;
        }
        // The regions' meshes must meet face to face: no face of three tets, and the two tets of
        // a face from two runs on its two sides (else two runs filled the same place, as where
        // regions' sides overlap). A face with a run's new point is that run's alone, so only the
        // faces of the model's points are looked at, sorted.
        struct Face {
            detail::TriKey v;
            int tet, apex;  // the tet, its fourth corner
            bool operator<(const Face& o) const { return v != o.v ? v < o.v : tet < o.tet; }
        };
        std::vector<Face> faces;
        const int n_model = static_cast<int>(in.points.size());
        for (std::size_t t = 0; t < out.tets.size(); ++t) {
            const auto& c = out.tets[t];
            for (int k = 0; k < 4; ++k) {
                const detail::TriKey f = detail::face_opposite(c, k);
                if (f.v[2] < n_model)
                    faces.push_back({f, static_cast<int>(t), c[static_cast<std::size_t>(k)]});
            }
        }
        std::sort(faces.begin(), faces.end());
        auto side = [&](const Face& f) {
            return orientation(out.points[static_cast<std::size_t>(f.v.v[0])],
                               out.points[static_cast<std::size_t>(f.v.v[1])],
                               out.points[static_cast<std::size_t>(f.v.v[2])],
                               out.points[static_cast<std::size_t>(f.apex)]);
        };
        for (std::size_t i = 0; i + 1 < faces.size(); ++i) {
            if (faces[i].v != faces[i + 1].v) continue;
            const bool three = i + 2 < faces.size() && faces[i + 2].v == faces[i].v;
            if (three || side(faces[i]) == side(faces[i + 1])) {
                const std::array<int, 3>& f = faces[i].v.v;
                why = "the meshes of the regions overlap at the face of points (" +
                      std::to_string(f[0]) + ", " + std::to_string(f[1]) + ", " +
                      std::to_string(f[2]) + ") at " +
                      format_point((out.points[static_cast<std::size_t>(f[0])] +
                                    out.points[static_cast<std::size_t>(f[1])] +
                                    out.points[static_cast<std::size_t>(f[2])]) /
                                   3.0);
                return std::nullopt;
            }
        }
        return out;
    }

    // Keeps the tets of `res` (a run on one region's PLC) on the region's side: the pieces that
    // the PLC's triangles part (neighbours across faces that are no triangle), each kept when a
    // tet of it has a face on a bounding triangle with its fourth corner on the region's side
    // (exact orientation). The neighbours follow the kept tets (none across a dropped one: only a
    // triangle parts them).
    static void keep_region_side(const PlcInput& plc,
                                 const std::vector<int>& side,
                                 EngineResult& res) {
        const std::size_t nt = res.tets.size();
        if (res.neighbours.size() != nt) {
            throw AlgorithmFailure("TetGen gave no neighbours");
        }
        std::unordered_map<detail::TriKey, int, detail::TriKeyHash> triangle_of;
        for (std::size_t t = 0; t < plc.triangles.size(); ++t) {
            const auto& q = plc.triangles[t];
            triangle_of.emplace(detail::TriKey(q[0], q[1], q[2]), static_cast<int>(t));
        }
        std::vector<int> piece(nt, -1);
        std::vector<char> keep_piece;
        std::vector<std::size_t> stack;
        for (std::size_t seed = 0; seed < nt; ++seed) {
            if (piece[seed] >= 0) continue;
            const int id = static_cast<int>(keep_piece.size());
            keep_piece.push_back(-1);  // undecided
            piece[seed] = id;
            stack.assign(1, seed);
            while (!stack.empty()) {
                const std::size_t t = stack.back();
                stack.pop_back();
                const auto& c = res.tets[t];
                for (int k = 0; k < 4; ++k) {
                    const auto found = triangle_of.find(detail::face_opposite(c, k));
                    const int tri = found == triangle_of.end() ? -1 : found->second;
                    if (tri >= 0) {
                        const int s = side[static_cast<std::size_t>(tri)];
                        if (s >= 0 && keep_piece[static_cast<std::size_t>(id)] < 0) {
                            const auto& q = plc.triangles[static_cast<std::size_t>(tri)];
                            const int o = orientation(res.points[static_cast<std::size_t>(q[0])],
                                                      res.points[static_cast<std::size_t>(q[1])],
                                                      res.points[static_cast<std::size_t>(q[2])],
                                                      res.points[static_cast<std::size_t>(
                                                          c[static_cast<std::size_t>(k)])]);
                            keep_piece[static_cast<std::size_t>(id)] = (o > 0) == (s == 1) ? 1 : 0;
                        }
                        continue;  // a triangle parts the pieces
                    }
                    const int nb = res.neighbours[t][static_cast<std::size_t>(k)];
                    if (nb >= 0 && piece[static_cast<std::size_t>(nb)] < 0) {
                        piece[static_cast<std::size_t>(nb)] = id;
                        stack.push_back(static_cast<std::size_t>(nb));
                    }
                }
            }
        }
        std::vector<int> index(nt, -1);  // the kept tets, numbered again
        int kept = 0;
        for (std::size_t t = 0; t < nt; ++t) {
            if (keep_piece[static_cast<std::size_t>(piece[t])] == 1) index[t] = kept++;
        }
        for (std::size_t t = 0; t < nt; ++t) {
            const int i = index[t];
            if (i < 0) continue;
            res.tets[static_cast<std::size_t>(i)] = res.tets[t];
            std::array<int, 4> nb = res.neighbours[t];
            for (int& n : nb) n = n >= 0 ? index[static_cast<std::size_t>(n)] : -1;
            res.neighbours[static_cast<std::size_t>(i)] = nb;
        }
        res.tets.resize(static_cast<std::size_t>(kept));
        res.neighbours.resize(static_cast<std::size_t>(kept));
    }
};

}  // namespace

std::string tetgen_switches(const TetParams& p, bool sized) {
    return TetGenEngine::switches(p, true, sized);
}

std::unique_ptr<TetEngine> make_hxt_engine();  // hxt_engine.cpp

std::unique_ptr<TetEngine> make_engine(const std::string& name) {
    if (name == "tetgen") {
        return std::make_unique<TetGenEngine>();
    }
    if (name == "hxt") {
        return make_hxt_engine();
    }
    throw InvalidInput("unknown volume engine '" + name + "' (known: tetgen, hxt)");
}

}  // namespace geomesh

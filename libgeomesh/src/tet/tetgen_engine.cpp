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

#define TETLIBRARY
#include <tetgen.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <sstream>

#include "engine_common.h"
#include "geomesh/core/error.h"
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
        const bool sized = params.sizing && (!in.point_spacing.empty() || in.volume_spacing);
        const std::string final_switches = switches(params, true, sized);
        // TetGen's metric refinement leaves edges of about 1.2 times the metric on average
        // (measured on RING A1 at 300 m: 1.20, the demo box at 150 m: 1.17). When gm-tet's size
        // adaptation follows, TetGen is asked for 1/1.2 of the target, so that the adaptation
        // has the spread to correct, not the mean: a third of the splits and collapses.
        const double scale = params.optimise && params.adapt_sizes ? 0.83 : 1.0;
        auto job = [&](std::FILE* out) -> int {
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
        IsolatedRun run = run_isolated(job, params.timeout_s);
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

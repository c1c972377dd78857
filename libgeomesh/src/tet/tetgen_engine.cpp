// The TetGen engine (TetGen 1.5 library, Debian's libtet1.5-dev): constrained Delaunay
// tetrahedralisation of the surface triangles with -pY (no Steiner point on the surface),
// quality refinement -q, optimisation -O, and sizing -m from a background mesh.
//
// TetGen runs in a child process (run_isolated): its assertions abort the process, and its
// errors are thrown as bare ints. Sizing takes two passes in the child: a first constrained
// tetrahedralisation without refinement becomes the background mesh, its nodes get the target
// spacing (surface nodes: their local edge length; the volume: sources, background, uniform
// spacing), graded by a Dijkstra sweep over its edges, and the second pass refines to it.

#define TETLIBRARY
#include <tetgen.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <queue>
#include <sstream>

#include "geomesh/core/error.h"
#include "geomesh/tet.h"

namespace geomesh {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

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

double distance(const REAL* a, const REAL* b) {
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
}

/// Target spacing at every node of `mesh` (a tetgenio output with tets): the known values,
/// then h(v) = min over u (h(u) + g * |uv|) along its edges (multi-source Dijkstra).
std::vector<double> graded_spacing(const tetgenio& mesh, const PlcInput& in, double gradation) {
    const auto n = static_cast<std::size_t>(mesh.numberofpoints);
    std::vector<double> h(n, kInf);
    for (std::size_t i = 0; i < n; ++i) {
        if (i < in.point_spacing.size()) h[i] = in.point_spacing[i];
        if (in.volume_spacing) {
            const REAL* p = &mesh.pointlist[3 * i];
            h[i] = std::min(h[i], in.volume_spacing(Vec3(p[0], p[1], p[2])));
        }
    }
    // Adjacency over tet edges (compressed rows; duplicates are harmless).
    std::vector<std::vector<int>> adj(n);
    for (int t = 0; t < mesh.numberoftetrahedra; ++t) {
        const int* c = &mesh.tetrahedronlist[4 * t];
        for (int a = 0; a < 4; ++a) {
            for (int b = a + 1; b < 4; ++b) {
                adj[static_cast<std::size_t>(c[a])].push_back(c[b]);
                adj[static_cast<std::size_t>(c[b])].push_back(c[a]);
            }
        }
    }
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    for (std::size_t i = 0; i < n; ++i) {
        if (std::isfinite(h[i])) queue.emplace(h[i], static_cast<int>(i));
    }
    while (!queue.empty()) {
        const auto [hv, v] = queue.top();
        queue.pop();
        if (hv > h[static_cast<std::size_t>(v)]) continue;
        for (int u : adj[static_cast<std::size_t>(v)]) {
            const double cand =
                hv + gradation * distance(&mesh.pointlist[3 * v], &mesh.pointlist[3 * u]);
            if (cand < h[static_cast<std::size_t>(u)]) {
                h[static_cast<std::size_t>(u)] = cand;
                queue.emplace(cand, u);
            }
        }
    }
    return h;
}

template <class T>
void put(std::FILE* f, const T* data, std::size_t count) {
    if (count && std::fwrite(data, sizeof(T), count, f) != count) {
        throw std::runtime_error("cannot write the engine result");
    }
}

template <class T>
const char* get(const char* p, const char* end, T* data, std::size_t count) {
    const std::size_t bytes = sizeof(T) * count;
    if (static_cast<std::size_t>(end - p) < bytes) {
        throw AlgorithmFailure("the engine's result is truncated");
    }
    if (bytes) std::memcpy(data, p, bytes);
    return p + bytes;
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
        auto job = [&](std::FILE* out) -> int {
            tetgenio plc, pass1, result;
            fill_plc(plc, in);
            tetgenio* bgm = nullptr;
            if (sized) {
                std::string s1 = switches(params, false, false) + "Q";
                tetrahedralize(s1.data(), &plc, &pass1);
                const std::vector<double> h = graded_spacing(pass1, in, params.gradation);
                pass1.numberofpointmtrs = 1;
                pass1.pointmtrlist = new REAL[h.size()];
                plc.numberofpointmtrs = 1;
                plc.pointmtrlist = new REAL[in.points.size()];
                for (std::size_t i = 0; i < h.size(); ++i) {
                    pass1.pointmtrlist[i] = std::isfinite(h[i]) ? h[i] : 0.0;
                    if (i < in.points.size()) plc.pointmtrlist[i] = pass1.pointmtrlist[i];
                }
                bgm = &pass1;
            }
            std::string s2 = final_switches + "Q";
            tetrahedralize(s2.data(), &plc, &result, nullptr, bgm);
            const std::uint64_t np = static_cast<std::uint64_t>(result.numberofpoints);
            const std::uint64_t nt = static_cast<std::uint64_t>(result.numberoftetrahedra);
            const std::uint64_t nm = result.numberofpointmtrs == 1 && result.pointmtrlist ? np : 0;
            const std::uint64_t nn = result.neighborlist ? nt : 0;
            if (result.numberofcorners != 4) {
                std::fprintf(stderr, "unexpected %d corners\n", result.numberofcorners);
                return 101;
            }
            put(out, &np, 1);
            put(out, &nt, 1);
            put(out, &nm, 1);
            put(out, &nn, 1);
            put(out, result.pointlist, np * 3);
            put(out, result.tetrahedronlist, nt * 4);
            if (nn) put(out, result.neighborlist, nt * 4);
            if (nm) put(out, result.pointmtrlist, np);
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
        EngineResult r;
        r.log = run.log;
        const char* p = run.data.data();
        const char* end = p + run.data.size();
        std::uint64_t np = 0, nt = 0, nm = 0, nn = 0;
        p = get(p, end, &np, 1);
        p = get(p, end, &nt, 1);
        p = get(p, end, &nm, 1);
        p = get(p, end, &nn, 1);
        std::vector<double> coords(np * 3);
        p = get(p, end, coords.data(), coords.size());
        r.points.resize(np);
        for (std::size_t i = 0; i < np; ++i)
            r.points[i] = Vec3(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]);
        r.tets.resize(nt);
        p = get(p, end, r.tets.data()->data(), nt * 4);
        if (nn) {
            r.neighbours.resize(nt);
            p = get(p, end, r.neighbours.data()->data(), nt * 4);
        }
        if (nm) {
            r.point_spacing.resize(np);
            p = get(p, end, r.point_spacing.data(), np);
        }
        static_assert(sizeof(std::array<int, 4>) == 4 * sizeof(int));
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

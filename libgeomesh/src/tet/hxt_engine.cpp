// The HXT engine: Gmsh 4.8's parallel Delaunay mesher (Debian's libgmsh-dev) fed the surface as
// discrete entities, one per patch, and one volume per region (a surface loop of the patches
// bounding it once; the patches with the region on both sides are embedded). Gmsh keeps the
// discrete surface meshes as they are; the volume mesh size is interpolated from the surface
// nodes, capped by the volume spacing (a size callback) when one is given.
//
// Gmsh orders some of its internal sets by memory address. Run on the heap the parent process
// left, the mesh changed with that heap's layout (measured: with the length of the output path
// and the size of the environment), also on one thread. So the child runs Gmsh on a new thread:
// glibc gives a new thread an arena of its own, fresh unless a thread that ended left one behind
// (gm-tet starts no thread before the engine), whose allocations then follow from Gmsh's own
// calls alone: on one thread the mesh is the same bytes from run to run (tests/cli/test_volume.py
// checks it). On several threads it is not (the threads race).
//
// Like TetGen, Gmsh runs in a child process (run_isolated). Gmsh carries its own modified copy of
// TetGen's classes (for HXT's boundary recovery) under the same symbol names as the TetGen
// library: linked into one program, one of the two would call the other's code. So libgmsh is
// not linked: the child process dlopen()s it with RTLD_DEEPBIND (its own symbols first) and calls
// its C API (gmshc.h) through the pointers it finds.

#include <dlfcn.h>
#include <gmshc.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <map>
#include <thread>

#include "engine_common.h"
#include "geomesh/core/error.h"
#include "geomesh/tet.h"

namespace geomesh {

namespace {

/// The C API of the dlopen()ed libgmsh.
struct Gmsh {
    void* lib = nullptr;
#define GM_GMSH_FN(name) decltype(&::name) name = nullptr
    GM_GMSH_FN(gmshInitialize);
    GM_GMSH_FN(gmshFinalize);
    GM_GMSH_FN(gmshOptionSetNumber);
    GM_GMSH_FN(gmshModelAdd);
    GM_GMSH_FN(gmshModelAddDiscreteEntity);
    GM_GMSH_FN(gmshModelMeshAddNodes);
    GM_GMSH_FN(gmshModelMeshAddElementsByType);
    GM_GMSH_FN(gmshModelGeoAddSurfaceLoop);
    GM_GMSH_FN(gmshModelGeoAddVolume);
    GM_GMSH_FN(gmshModelGeoSynchronize);
    GM_GMSH_FN(gmshModelMeshEmbed);
    GM_GMSH_FN(gmshModelMeshSetSizeCallback);
    GM_GMSH_FN(gmshModelMeshGenerate);
    GM_GMSH_FN(gmshModelMeshGetNodes);
    GM_GMSH_FN(gmshModelMeshGetElementsByType);
    GM_GMSH_FN(gmshLoggerGetLastError);
    GM_GMSH_FN(gmshFree);
#undef GM_GMSH_FN

    /// Loads the library; \throws std::runtime_error naming what is missing.
    Gmsh() {
        for (const char* name : {"libgmsh.so.4.8", "libgmsh.so"}) {
            lib = dlopen(name, RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
            if (lib) break;
        }
        if (!lib) {
            throw std::runtime_error(std::string("cannot load Gmsh's library (libgmsh4.8): ") +
                                     dlerror());
        }
        auto load = [&](auto& fn, const char* name) {
            fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(dlsym(lib, name));
            if (!fn) throw std::runtime_error(std::string("libgmsh has no ") + name);
        };
#define GM_GMSH_LOAD(name) load(name, #name)
        GM_GMSH_LOAD(gmshInitialize);
        GM_GMSH_LOAD(gmshFinalize);
        GM_GMSH_LOAD(gmshOptionSetNumber);
        GM_GMSH_LOAD(gmshModelAdd);
        GM_GMSH_LOAD(gmshModelAddDiscreteEntity);
        GM_GMSH_LOAD(gmshModelMeshAddNodes);
        GM_GMSH_LOAD(gmshModelMeshAddElementsByType);
        GM_GMSH_LOAD(gmshModelGeoAddSurfaceLoop);
        GM_GMSH_LOAD(gmshModelGeoAddVolume);
        GM_GMSH_LOAD(gmshModelGeoSynchronize);
        GM_GMSH_LOAD(gmshModelMeshEmbed);
        GM_GMSH_LOAD(gmshModelMeshSetSizeCallback);
        GM_GMSH_LOAD(gmshModelMeshGenerate);
        GM_GMSH_LOAD(gmshModelMeshGetNodes);
        GM_GMSH_LOAD(gmshModelMeshGetElementsByType);
        GM_GMSH_LOAD(gmshLoggerGetLastError);
        GM_GMSH_LOAD(gmshFree);
#undef GM_GMSH_LOAD
    }
    /// Throws Gmsh's last error when `ierr` is set.
    void check(int ierr, const char* what) const {
        if (ierr == 0) return;
        char* msg = nullptr;
        int e2 = 0;
        gmshLoggerGetLastError(&msg, &e2);
        std::string text = msg ? msg : "";
        if (msg) gmshFree(msg);
        throw std::runtime_error(std::string(what) + " failed: " + text);
    }
};

double size_callback(int, int, double x, double y, double z, void* data) {
    const auto* f = static_cast<const std::function<double(const Vec3&)>*>(data);
    const double h = (*f)(Vec3(x, y, z));
    return std::isfinite(h) ? h : 1e22;
}

class HxtEngine : public TetEngine {
public:
    std::string name() const override { return "hxt"; }

    EngineResult run(const PlcInput& in, const TetParams& params) const override {
#ifdef __SANITIZE_ADDRESS__
        // AddressSanitizer refuses dlopen(RTLD_DEEPBIND) (google/sanitizers#611).
        (void)in;
        (void)params;
        throw AlgorithmFailure(
            "the hxt engine is not available in a sanitizer build (AddressSanitizer cannot load "
            "Gmsh with RTLD_DEEPBIND)");
#endif
        if (in.volumes.empty() || in.triangle_patch.size() != in.triangles.size()) {
            throw InvalidInput(
                "the hxt engine meshes region by region: the model needs regions (patch sides); "
                "use --engine tetgen for a model without them");
        }
        auto job = [&](std::FILE* out) -> int {
            const Gmsh g;
            int ierr = 0;
            g.gmshInitialize(0, nullptr, 0, &ierr);
            g.check(ierr, "gmshInitialize");
            auto option = [&](const char* name, double value) {
                g.gmshOptionSetNumber(name, value, &ierr);
                g.check(ierr, name);
            };
            option("General.Terminal", 1);
            option("General.Verbosity", 2);  // errors and warnings
            option("General.NumThreads", params.threads);
            option("Mesh.MaxNumThreads3D", params.threads);
            option("Mesh.Algorithm3D", 10);  // HXT
            option("Mesh.Optimize", params.optimise_level > 0 ? 1 : 0);
            g.gmshModelAdd("geomesh", &ierr);
            g.check(ierr, "gmshModelAdd");
            // One discrete surface per patch (tag patch + 1); nodes tagged index + 1.
            std::map<int, std::vector<std::size_t>> patch_nodes;
            for (std::size_t t = 0; t < in.triangles.size(); ++t) {
                auto& list = patch_nodes[in.triangle_patch[t]];
                for (int v : in.triangles[t]) list.push_back(static_cast<std::size_t>(v) + 1);
            }
            std::vector<char> added(in.points.size(), 0);
            for (auto& [patch, tags] : patch_nodes) {
                g.gmshModelAddDiscreteEntity(2, patch + 1, nullptr, 0, &ierr);
                g.check(ierr, "gmshModelAddDiscreteEntity");
                std::vector<std::size_t> node_tags;
                std::vector<double> xyz;
                for (std::size_t tag : tags) {
                    if (added[tag - 1]) continue;
                    added[tag - 1] = 1;
                    node_tags.push_back(tag);
                    for (int k = 0; k < 3; ++k) xyz.push_back(in.points[tag - 1][k]);
                }
                g.gmshModelMeshAddNodes(2, patch + 1, node_tags.data(), node_tags.size(),
                                        xyz.data(), xyz.size(), nullptr, 0, &ierr);
                g.check(ierr, "gmshModelMeshAddNodes");
            }
            std::size_t element = 1;
            for (auto& [patch, tags] : patch_nodes) {
                std::vector<std::size_t> ids(tags.size() / 3);
                for (std::size_t& id : ids) id = element++;
                g.gmshModelMeshAddElementsByType(patch + 1, 2, ids.data(), ids.size(), tags.data(),
                                                 tags.size(), &ierr);
                g.check(ierr, "gmshModelMeshAddElementsByType");
            }
            for (const PlcInput::Volume& v : in.volumes) {
                std::vector<int> loop;
                for (int p : v.boundary) loop.push_back(p + 1);
                const int l = g.gmshModelGeoAddSurfaceLoop(loop.data(), loop.size(), -1, &ierr);
                g.check(ierr, "gmshModelGeoAddSurfaceLoop");
                int shell[1] = {l};
                g.gmshModelGeoAddVolume(shell, 1, v.region + 1, &ierr);
                g.check(ierr, "gmshModelGeoAddVolume");
            }
            g.gmshModelGeoSynchronize(&ierr);
            g.check(ierr, "gmshModelGeoSynchronize");
            for (const PlcInput::Volume& v : in.volumes) {
                if (v.inside.empty()) continue;
                std::vector<int> tags;
                for (int p : v.inside) tags.push_back(p + 1);
                g.gmshModelMeshEmbed(2, tags.data(), tags.size(), 3, v.region + 1, &ierr);
                g.check(ierr, "gmshModelMeshEmbed");
            }
            if (in.volume_spacing) {
                g.gmshModelMeshSetSizeCallback(
                    &size_callback,
                    const_cast<std::function<double(const Vec3&)>*>(&in.volume_spacing), &ierr);
                g.check(ierr, "gmshModelMeshSetSizeCallback");
            }
            g.gmshModelMeshGenerate(3, &ierr);
            g.check(ierr, "gmshModelMeshGenerate");
            // Points: the input first (tags 1..N), then the new ones in tag order.
            std::size_t *tags_p = nullptr, n_tags = 0, n_coord = 0, n_param = 0;
            double *coord_p = nullptr, *param_p = nullptr;
            g.gmshModelMeshGetNodes(&tags_p, &n_tags, &coord_p, &n_coord, &param_p, &n_param, -1,
                                    -1, 0, 0, &ierr);
            g.check(ierr, "gmshModelMeshGetNodes");
            const std::vector<std::size_t> tags(tags_p, tags_p + n_tags);
            const std::vector<double> coords(coord_p, coord_p + n_coord);
            g.gmshFree(tags_p);
            g.gmshFree(coord_p);
            if (param_p) g.gmshFree(param_p);
            std::size_t max_tag = in.points.size();
            for (std::size_t tag : tags) max_tag = std::max(max_tag, tag);
            std::vector<std::int64_t> index(max_tag + 1, -1);
            std::vector<double> pts(in.points.size() * 3);
            for (std::size_t i = 0; i < in.points.size(); ++i) {
                for (int k = 0; k < 3; ++k)
                    pts[3 * i + static_cast<std::size_t>(k)] = in.points[i][k];
                index[i + 1] = static_cast<std::int64_t>(i);
            }
            // Gmsh may renumber nodes: the input points are found by their exact coordinates.
            std::map<std::array<double, 3>, std::size_t> input;
            for (std::size_t i = 0; i < in.points.size(); ++i) {
                input.emplace(
                    std::array<double, 3>{in.points[i][0], in.points[i][1], in.points[i][2]}, i);
            }
            std::fill(index.begin(), index.end(), -1);
            std::vector<std::pair<std::size_t, std::size_t>> extra;  // tag, position in coords
            for (std::size_t i = 0; i < tags.size(); ++i) {
                const std::array<double, 3> c{coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]};
                auto it = input.find(c);
                if (it != input.end()) {
                    index[tags[i]] = static_cast<std::int64_t>(it->second);
                } else {
                    extra.emplace_back(tags[i], i);
                }
            }
            std::sort(extra.begin(), extra.end());
            for (const auto& [tag, i] : extra) {
                index[tag] = static_cast<std::int64_t>(pts.size() / 3);
                for (int k = 0; k < 3; ++k)
                    pts.push_back(coords[3 * i + static_cast<std::size_t>(k)]);
            }
            std::vector<int> tets;
            for (const PlcInput::Volume& v : in.volumes) {
                std::size_t *ids_p = nullptr, n_ids = 0, *nodes_p = nullptr, n_nodes = 0;
                g.gmshModelMeshGetElementsByType(4, &ids_p, &n_ids, &nodes_p, &n_nodes,
                                                 v.region + 1, 0, 1, &ierr);
                g.check(ierr, "gmshModelMeshGetElementsByType");
                for (std::size_t i = 0; i < n_nodes; ++i) {
                    const std::size_t tag = nodes_p[i];
                    if (tag > max_tag || index[tag] < 0) {
                        std::fprintf(stderr, "a tet refers to unknown node %zu\n", tag);
                        return 101;
                    }
                    tets.push_back(static_cast<int>(index[tag]));
                }
                g.gmshFree(ids_p);
                g.gmshFree(nodes_p);
            }
            g.gmshFinalize(&ierr);
            const std::uint64_t np = pts.size() / 3, nt = tets.size() / 4;
            detail::write_engine_result(out, pts.data(), np, tets.data(), nt, nullptr, nullptr);
            return 0;
        };
        IsolatedRun run = run_isolated(
            [&](std::FILE* f) -> int {
                int rc = 0;
                std::exception_ptr error;
                std::thread worker([&] {  // a fresh heap arena: see the top of this file
                    try {
                        rc = job(f);
                    } catch (const std::string& e) {  // Gmsh's errors
                        std::fprintf(stderr, "gmsh: %s\n", e.c_str());
                        rc = 102;
                    } catch (...) {
                        error = std::current_exception();
                    }
                });
                worker.join();
                if (error) std::rethrow_exception(error);
                return rc;
            },
            params.timeout_s);
        if (!run.ok) {
            std::string tail = run.log;
            if (tail.size() > 2000) tail = "..." + tail.substr(tail.size() - 2000);
            throw AlgorithmFailure("Gmsh HXT " + run.describe() +
                                   (tail.empty() ? std::string() : "; it said:\n" + tail));
        }
        EngineResult r = detail::read_engine_result(run.data);
        r.log = run.log;
        return r;
    }
};

}  // namespace

std::unique_ptr<TetEngine> make_hxt_engine() { return std::make_unique<HxtEngine>(); }

}  // namespace geomesh

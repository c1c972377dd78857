// bench_cgal_remesh: the peer of gm-remesh in bench/remesh.sh. Reads a model with geomesh,
// remeshes every surface with CGAL's isotropic_remeshing (uniform target edge length, borders,
// ridges, shared curves and patch borders constrained) and writes the result with geomesh, so
// both tools are measured by the same gm-quality on the same input.
//
// Usage: bench_cgal_remesh IN... --spacing H -o OUT.inp [--iterations N] [--ridge-angle-deg A]
//                          [--resample-borders]
// stdout: one JSON line {"tool":"cgal_isotropic_remeshing","seconds":...,...}; "seconds" times
// only the CGAL calls (split_long_edges on the constraints + isotropic_remeshing), not I/O or
// the conversions.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Surface_mesh.h>

#include <CLI/CLI.hpp>
#include <array>
#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geomesh/core/analysis.h"
#include "geomesh/core/error.h"
#include "geomesh/core/model.h"
#include "geomesh/io/io.h"

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using CgalMesh = CGAL::Surface_mesh<Point>;
using CVertex = CgalMesh::Vertex_index;
using CEdge = CgalMesh::Edge_index;
using CFace = CgalMesh::Face_index;
namespace pmp = CGAL::Polygon_mesh_processing;

constexpr std::uint8_t kConstrainedFlags =
    geomesh::kEdgeBoundary | geomesh::kEdgeRidge | geomesh::kEdgeCurve | geomesh::kEdgeLocked;

struct Options {
    std::vector<std::string> inputs;
    std::string output;
    double spacing = 0.0;
    unsigned iterations = 3;
    double ridge_angle_deg = 60.0;  // gm-remesh's default
    bool resample_borders = false;
};

/// One geomesh surface as a CGAL mesh, with the constrained edges and the face patches.
struct Converted {
    CgalMesh mesh;
    CgalMesh::Property_map<CEdge, bool> constrained;
    CgalMesh::Property_map<CFace, int> patch;
};

void to_cgal(const geomesh::Surface& s, Converted& c) {
    const geomesh::TriMesh& m = s.mesh;
    c.constrained = c.mesh.add_property_map<CEdge, bool>("e:constrained", false).first;
    c.patch = c.mesh.add_property_map<CFace, int>("f:patch", -1).first;
    std::vector<CVertex> vmap(m.n_vertices());
    for (auto v : m.vertices()) {
        const geomesh::Vec3& p = m.point(v);
        vmap[v.idx()] = c.mesh.add_vertex(Point(p[0], p[1], p[2]));
    }
    for (auto f : m.faces()) {
        std::array<CVertex, 3> t;
        int k = 0;
        for (auto v : m.fv_range(f)) {
            t[k++] = vmap[v.idx()];
        }
        const CFace cf = c.mesh.add_face(t[0], t[1], t[2]);
        if (cf == CgalMesh::null_face()) {
            throw geomesh::InvalidInput("surface " + s.name + ", face " + std::to_string(f.idx()) +
                                        ": refused by Surface_mesh");
        }
        c.patch[cf] = m.property(s.prop.patch, f);
    }
    // Constrained: boundary, ridge, shared-curve and locked edges (e:flags), patch borders and
    // every CGAL border edge.
    for (auto e : m.edges()) {
        auto h = m.halfedge_handle(e, 0);
        const CVertex a = vmap[m.from_vertex_handle(h).idx()];
        const CVertex b = vmap[m.to_vertex_handle(h).idx()];
        const auto ch = c.mesh.halfedge(a, b);
        if (ch == CgalMesh::null_halfedge()) {
            continue;
        }
        bool is_constrained = (m.property(s.prop.edge_flags, e) & kConstrainedFlags) != 0;
        if (!m.is_boundary(e)) {
            const auto f0 = m.face_handle(h);
            const auto f1 = m.face_handle(m.opposite_halfedge_handle(h));
            is_constrained =
                is_constrained || m.property(s.prop.patch, f0) != m.property(s.prop.patch, f1);
        }
        c.constrained[c.mesh.edge(ch)] = is_constrained || c.mesh.is_border(c.mesh.edge(ch));
    }
}

/// split_long_edges creates faces without a patch (it takes no face_patch_map): each new face
/// shares an unconstrained edge with the face it was split from, so flood the patch ids over
/// unconstrained edges.
void fill_patches(Converted& c) {
    bool changed = true;
    while (changed) {
        changed = false;
        for (CFace f : c.mesh.faces()) {
            if (c.patch[f] != -1) {
                continue;
            }
            for (auto h : CGAL::halfedges_around_face(c.mesh.halfedge(f), c.mesh)) {
                const auto o = c.mesh.opposite(h);
                if (!c.mesh.is_border(o) && !c.constrained[c.mesh.edge(h)] &&
                    c.patch[c.mesh.face(o)] != -1) {
                    c.patch[f] = c.patch[c.mesh.face(o)];
                    changed = true;
                    break;
                }
            }
        }
    }
}

/// Remeshes `c` in place; returns the seconds spent in CGAL.
double remesh(Converted& c, const Options& opt) {
    std::vector<CEdge> constrained_edges;
    for (CEdge e : c.mesh.edges()) {
        if (c.constrained[e]) {
            constrained_edges.push_back(e);
        }
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (!opt.resample_borders) {
        // Protected constraints must not be longer than 4/3 of the target (CGAL's precondition,
        // and the remesher may not terminate otherwise): split them to the target first, as the
        // CGAL manual's example does.
        pmp::split_long_edges(constrained_edges, opt.spacing, c.mesh,
                              pmp::parameters::edge_is_constrained_map(c.constrained));
    }
    const auto t1 = std::chrono::steady_clock::now();
    fill_patches(c);  // not timed: only our bookkeeping of patch ids
    const auto t2 = std::chrono::steady_clock::now();
    pmp::isotropic_remeshing(faces(c.mesh), opt.spacing, c.mesh,
                             pmp::parameters::number_of_iterations(opt.iterations)
                                 .protect_constraints(!opt.resample_borders)
                                 .edge_is_constrained_map(c.constrained)
                                 .face_patch_map(c.patch));
    const auto t3 = std::chrono::steady_clock::now();
    return std::chrono::duration<double>(t1 - t0).count() +
           std::chrono::duration<double>(t3 - t2).count();
}

/// Adds the remeshed `c` to `out` as a copy of `src`'s identity. Vertices at exactly the same
/// point as a vertex of an earlier surface share its node, so shared curves (protected, hence
/// split identically on both sides) stay linked.
void from_cgal(const Converted& c,
               const geomesh::Surface& src,
               geomesh::Model& out,
               std::map<std::array<double, 3>, int>& nodes,
               int& next_node) {
    out.surfaces.emplace_back(src.id, src.name, src.kind);
    geomesh::Surface& s = out.surfaces.back();
    s.info = src.info;
    std::map<std::array<double, 3>, int> own;  // within a surface, never weld
    std::vector<geomesh::VertexHandle> vmap(c.mesh.number_of_vertices() +
                                            c.mesh.number_of_removed_vertices());
    for (CVertex v : c.mesh.vertices()) {
        const Point& p = c.mesh.point(v);
        const std::array<double, 3> key{p.x(), p.y(), p.z()};
        int node = -1;
        auto it = nodes.find(key);
        if (it != nodes.end() && own.count(key) == 0) {
            node = it->second;
        } else {
            node = next_node++;
            nodes.emplace(key, node);
        }
        own.emplace(key, node);
        vmap[v.idx()] = s.add_vertex(geomesh::Vec3(p.x(), p.y(), p.z()), node);
    }
    for (CFace f : c.mesh.faces()) {
        std::array<geomesh::VertexHandle, 3> t;
        int k = 0;
        for (CVertex v : CGAL::vertices_around_face(c.mesh.halfedge(f), c.mesh)) {
            t[k++] = vmap[v.idx()];
        }
        if (!s.add_face(t[0], t[1], t[2], c.patch[f]).is_valid()) {
            throw geomesh::AlgorithmFailure("surface " + s.name + ": OpenMesh refused face " +
                                            std::to_string(f.idx()) + " of the CGAL result");
        }
    }
}

int run(const Options& opt) {
    geomesh::Model in = geomesh::read_models(opt.inputs);
    geomesh::FeatureParams fp;
    fp.ridge_angle_deg = opt.ridge_angle_deg;
    geomesh::detect_features(in, fp);

    geomesh::Model out;
    out.meta = in.meta;
    out.patches = in.patches;
    out.regions = in.regions;
    std::map<std::array<double, 3>, int> nodes;
    int next_node = 0;
    double seconds = 0.0;
    std::size_t input_triangles = 0, output_triangles = 0;
    for (const geomesh::Surface& s : in.surfaces) {
        Converted c;
        to_cgal(s, c);
        input_triangles += c.mesh.number_of_faces();
        seconds += remesh(c, opt);
        output_triangles += c.mesh.number_of_faces();
        from_cgal(c, s, out, nodes, next_node);
    }
    out.rebuild_links();
    geomesh::write_model(out, opt.output);

    nlohmann::json j;
    j["tool"] = "cgal_isotropic_remeshing";
    j["cgal_version"] = CGAL_VERSION_STR;
    j["seconds"] = seconds;
    j["iterations"] = opt.iterations;
    j["spacing"] = opt.spacing;
    j["borders"] = opt.resample_borders ? "constrained, resampled" : "protected";
    j["surfaces"] = in.surfaces.size();
    j["input_triangles"] = input_triangles;
    j["output_triangles"] = output_triangles;
    std::cout << j.dump() << "\n";
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"bench_cgal_remesh: CGAL isotropic_remeshing of every surface (benchmark peer)",
                 "bench_cgal_remesh"};
    Options opt;
    app.add_option("input", opt.inputs, "input files (any format geomesh reads; merged)")
        ->required();
    app.add_option("-o,--output", opt.output, "output model (e.g. OUT.inp)")->required();
    app.add_option("--spacing", opt.spacing, "target edge length [model units]")
        ->required()
        ->check(CLI::PositiveNumber);
    app.add_option("--iterations", opt.iterations, "isotropic_remeshing iterations (CGAL: 1)")
        ->capture_default_str()
        ->check(CLI::Range(1u, 100u));
    app.add_option("--ridge-angle-deg", opt.ridge_angle_deg,
                   "dihedral angle beyond which an edge is a constrained ridge; 0 = none")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 179.0));
    app.add_flag("--resample-borders", opt.resample_borders,
                 "let CGAL split and collapse constrained edges instead of protecting them");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    try {
        return run(opt);
    } catch (const geomesh::IoError& e) {
        std::cerr << "bench_cgal_remesh: " << e.what() << "\n";
        return 3;
    } catch (const geomesh::InvalidInput& e) {
        std::cerr << "bench_cgal_remesh: " << e.what() << "\n";
        return 3;
    } catch (const std::exception& e) {
        std::cerr << "bench_cgal_remesh: " << e.what() << "\n";
        return 1;
    }
}

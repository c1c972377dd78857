// bench_cgal_corefine: the peer of gm-intersect in bench/intersect.sh. Reads a model with
// geomesh, makes every surface a CGAL Surface_mesh with exact constructions (Epeck) and
// corefines the surfaces pairwise, surface by surface, faults first: for k = 1..n-1, every
// i < k whose bounding box overlaps that of k, CGAL::Polygon_mesh_processing::corefine(k, i).
// The result is conforming along every intersection curve. No box, no clipping, no regions:
// only what CGAL's corefinement does.
//
// Usage: bench_cgal_corefine IN... [-o OUT.obj] [--no-self-intersection-check]
// stdout: one JSON line {"tool":"cgal_corefine","seconds":...,"surfaces":...,"pairs":...,
// "triangles_in":...,"triangles_out":...,...}; "seconds" times only the corefine calls, not
// I/O or the conversions. A pair on which corefine throws (e.g. a self-intersection next to the
// intersection, which CGAL's precondition forbids) is counted in "pairs_failed" and skipped.

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Surface_mesh.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "geomesh/core/error.h"
#include "geomesh/core/model.h"
#include "geomesh/io/io.h"

namespace {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Point = Kernel::Point_3;
using CgalMesh = CGAL::Surface_mesh<Point>;
using CVertex = CgalMesh::Vertex_index;
using CFace = CgalMesh::Face_index;
namespace pmp = CGAL::Polygon_mesh_processing;

/// Failures listed by name in the JSON (all are counted).
constexpr std::size_t kMaxListedFailures = 20;

struct Options {
    std::vector<std::string> inputs;
    std::string output;
    bool is_self_intersection_check = true;
};

struct Item {
    const geomesh::Surface* source = nullptr;
    CgalMesh mesh;
    CGAL::Bbox_3 bbox;
};

void to_cgal(const geomesh::Surface& s, Item& item) {
    const geomesh::TriMesh& m = s.mesh;
    item.source = &s;
    std::vector<CVertex> vmap(m.n_vertices());
    double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                    std::numeric_limits<double>::max()};
    double hi[3] = {-lo[0], -lo[1], -lo[2]};
    for (auto v : m.vertices()) {
        const geomesh::Vec3& p = m.point(v);
        vmap[v.idx()] = item.mesh.add_vertex(Point(p[0], p[1], p[2]));
        for (int c = 0; c < 3; ++c) {
            lo[c] = std::min(lo[c], p[c]);
            hi[c] = std::max(hi[c], p[c]);
        }
    }
    item.bbox = CGAL::Bbox_3(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    for (auto f : m.faces()) {
        std::array<CVertex, 3> t;
        int k = 0;
        for (auto v : m.fv_range(f)) {
            t[k++] = vmap[v.idx()];
        }
        if (item.mesh.add_face(t[0], t[1], t[2]) == CgalMesh::null_face()) {
            throw geomesh::InvalidInput("surface " + s.name + ", face " + std::to_string(f.idx()) +
                                        ": refused by Surface_mesh");
        }
    }
}

/// CGAL::to_double(CGAL::exact(v)), without the exact evaluation when the interval
/// approximation is a single double (input points): then that double is the exact value.
double rounded(const Kernel::FT& v) {
    const auto& i = v.approx();
    return i.inf() == i.sup() ? i.inf() : CGAL::to_double(CGAL::exact(v));
}

/// Writes every surface as its own .obj group (geomesh's dialect), points rounded to double.
/// Points shared by two surfaces are the same exact point in both, so they round alike and
/// geomesh's reader welds them again.
void write_obj(const std::vector<Item>& items, const std::string& path) {
    geomesh::write_file_atomically(path, [&](std::ostream& out) {
        out << "# geomesh model units=m name=cgal_corefine\n";
        char buf[128];
        // .obj numbers of each surface's vertices (removed ones, if any, are skipped).
        std::vector<std::vector<std::size_t>> numbers(items.size());
        std::size_t next = 1;
        for (std::size_t k = 0; k < items.size(); ++k) {
            const CgalMesh& m = items[k].mesh;
            numbers[k].assign(m.number_of_vertices() + m.number_of_removed_vertices(), 0);
            for (CVertex v : m.vertices()) {
                const Point& p = m.point(v);
                std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", rounded(p.x()),
                              rounded(p.y()), rounded(p.z()));
                out << buf;
                numbers[k][v.idx()] = next++;
            }
        }
        for (std::size_t k = 0; k < items.size(); ++k) {
            const CgalMesh& m = items[k].mesh;
            const geomesh::Surface& s = *items[k].source;
            out << "# geomesh surface id=" << s.id << " kind=" << geomesh::to_string(s.kind)
                << " name=" << s.name << "\ng surface_" << s.id << "\n";
            for (CFace f : m.faces()) {
                out << "f";
                for (CVertex v : CGAL::vertices_around_face(m.halfedge(f), m)) {
                    out << ' ' << numbers[k][v.idx()];
                }
                out << '\n';
            }
        }
    });
}

int run(const Options& opt) {
    const geomesh::Model model = geomesh::read_models(opt.inputs);
    // Faults first (gm-intersect's order), then the rest, each in input order.
    std::vector<const geomesh::Surface*> order;
    for (const geomesh::Surface& s : model.surfaces) {
        order.push_back(&s);
    }
    std::stable_partition(order.begin(), order.end(), [](const geomesh::Surface* s) {
        return s->kind == geomesh::SurfaceKind::fault;
    });
    std::vector<Item> items(order.size());
    std::size_t triangles_in = 0;
    for (std::size_t k = 0; k < order.size(); ++k) {
        to_cgal(*order[k], items[k]);
        triangles_in += items[k].mesh.number_of_faces();
    }

    double seconds = 0.0;
    std::size_t pairs = 0, pairs_cut = 0, pairs_failed = 0, failed_self_intersection = 0;
    nlohmann::json failures = nlohmann::json::array();
    for (std::size_t k = 1; k < items.size(); ++k) {
        for (std::size_t i = 0; i < k; ++i) {
            if (!CGAL::do_overlap(items[k].bbox, items[i].bbox)) {
                continue;
            }
            ++pairs;
            const std::size_t before =
                items[k].mesh.number_of_faces() + items[i].mesh.number_of_faces();
            std::string error;
            const auto t0 = std::chrono::steady_clock::now();
            try {
                pmp::corefine(
                    items[k].mesh, items[i].mesh,
                    pmp::parameters::throw_on_self_intersection(opt.is_self_intersection_check));
            } catch (const pmp::Corefinement::Self_intersection_exception& e) {
                ++failed_self_intersection;
                error = e.what();
            } catch (const std::exception& e) {
                error = e.what();
            }
            seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (!error.empty()) {
                ++pairs_failed;
                if (failures.size() < kMaxListedFailures) {
                    failures.push_back(
                        {{"surfaces", {order[k]->name, order[i]->name}}, {"error", error}});
                }
                std::cerr << "bench_cgal_corefine: " << order[k]->name << " x " << order[i]->name
                          << ": " << error << "\n";
            } else if (items[k].mesh.number_of_faces() + items[i].mesh.number_of_faces() !=
                       before) {
                ++pairs_cut;
            }
        }
    }
    std::size_t triangles_out = 0;
    for (const Item& it : items) {
        triangles_out += it.mesh.number_of_faces();
    }
    if (!opt.output.empty()) {
        write_obj(items, opt.output);
    }

    nlohmann::json j;
    j["tool"] = "cgal_corefine";
    j["cgal_version"] = CGAL_VERSION_STR;
    j["kernel"] = "Epeck";
    j["seconds"] = seconds;
    j["surfaces"] = items.size();
    j["pairs"] = pairs;  // pairs with overlapping bounding boxes: corefine was called
    j["pairs_cut"] = pairs_cut;
    j["pairs_failed"] = pairs_failed;
    j["pairs_failed_self_intersection"] = failed_self_intersection;
    j["failures"] = failures;
    j["self_intersection_check"] = opt.is_self_intersection_check;
    j["triangles_in"] = triangles_in;
    j["triangles_out"] = triangles_out;
    std::cout << j.dump() << "\n";
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "bench_cgal_corefine: pairwise CGAL corefinement of every surface, Epeck "
        "(benchmark peer of gm-intersect)",
        "bench_cgal_corefine"};
    Options opt;
    app.add_option("input", opt.inputs, "input files (any format geomesh reads; merged)")
        ->required();
    app.add_option("-o,--output", opt.output, "write the corefined surfaces (.obj)");
    bool no_check = false;
    app.add_flag("--no-self-intersection-check", no_check,
                 "do not ask CGAL to check for self-intersections near each intersection "
                 "(undefined behaviour on such input)");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    opt.is_self_intersection_check = !no_check;
    try {
        return run(opt);
    } catch (const geomesh::IoError& e) {
        std::cerr << "bench_cgal_corefine: " << e.what() << "\n";
        return 3;
    } catch (const geomesh::InvalidInput& e) {
        std::cerr << "bench_cgal_corefine: " << e.what() << "\n";
        return 3;
    } catch (const std::exception& e) {
        std::cerr << "bench_cgal_corefine: " << e.what() << "\n";
        return 1;
    }
}

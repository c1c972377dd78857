// bench_cgal_tet_remesh: the other candidate of issue 18, measured in bench/tet_band.sh. Reads a
// tet mesh in MEDIT form (tets with their region as reference, the model's surface triangles
// with their surface as reference), builds CGAL's remeshing triangulation from it, runs CGAL
// 5.5's tetrahedral_isotropic_remeshing at a uniform target edge length with the boundaries not
// remeshed (every listed triangle and every facet between two regions kept as it is) and
// writes the result in the same form.
//
// Usage: bench_cgal_tet_remesh IN.mesh --spacing H -o OUT.mesh [--iterations N]
// stdout: one JSON line {"tool":"cgal_tetrahedral_isotropic_remeshing","seconds":...,...};
// "seconds" times only tetrahedral_isotropic_remeshing, not the reading, the building of the
// triangulation or the writing.
// The domain must be convex (the model's box): CGAL closes the triangulation by infinite cells
// on the outer boundary.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Mesh_3/tet_soup_to_c3t3.h>
#include <CGAL/Tetrahedral_remeshing/Remeshing_triangulation_3.h>
#include <CGAL/tetrahedral_remeshing.h>

#include <CLI/CLI.hpp>
#include <array>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Remeshing = CGAL::Tetrahedral_remeshing::Remeshing_triangulation_3<Kernel>;
using Point = Remeshing::Point;
using Patch = Remeshing::Cell::Surface_patch_index;

struct Medit {
    std::vector<Point> points;
    std::vector<std::array<int, 5>> tets;           // 0-based corners, region (>= 1)
    std::map<std::array<int, 3>, Patch> triangles;  // 0-based, smallest corner first
};

Medit read_medit(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open");
    Medit m;
    std::string word;
    while (in >> word && word != "End") {
        if (word == "Vertices") {
            std::size_t n = 0;
            in >> n;
            for (std::size_t i = 0; i < n; ++i) {
                double x = 0, y = 0, z = 0;
                int ref = 0;
                in >> x >> y >> z >> ref;
                m.points.emplace_back(x, y, z);
            }
        } else if (word == "Triangles") {
            std::size_t n = 0;
            in >> n;
            for (std::size_t i = 0; i < n; ++i) {
                std::array<int, 3> t{};
                int ref = 0;
                in >> t[0] >> t[1] >> t[2] >> ref;
                for (int& v : t) --v;
                std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
                m.triangles.emplace(t, Patch(ref));
            }
        } else if (word == "Tetrahedra") {
            std::size_t n = 0;
            in >> n;
            for (std::size_t i = 0; i < n; ++i) {
                std::array<int, 5> t{};
                in >> t[0] >> t[1] >> t[2] >> t[3] >> t[4];
                for (int k = 0; k < 4; ++k) --t[k];
                m.tets.push_back(t);
            }
        }
    }
    if (!in && !in.eof()) throw std::runtime_error(path + ": not a MEDIT mesh");
    if (m.tets.empty()) throw std::runtime_error(path + ": no tetrahedron");
    return m;
}

void write_medit(const Remeshing& tr, const std::string& path, std::size_t* tets_out) {
    std::map<Remeshing::Vertex_handle, int> index;
    std::vector<Remeshing::Cell_handle> cells;
    for (auto c : tr.finite_cell_handles()) {
        if (c->subdomain_index() == 0) continue;
        cells.push_back(c);
        for (int i = 0; i < 4; ++i) index.emplace(c->vertex(i), 0);
    }
    std::ofstream out(path);
    out.precision(17);
    out << "MeshVersionFormatted 1\nDimension 3\nVertices\n" << index.size() << "\n";
    int next = 1;
    for (auto& [v, i] : index) {
        i = next++;
        out << v->point().x() << " " << v->point().y() << " " << v->point().z() << " 0\n";
    }
    out << "Tetrahedra\n" << cells.size() << "\n";
    for (auto c : cells) {
        for (int i = 0; i < 4; ++i) out << index[c->vertex(i)] << " ";
        out << c->subdomain_index() << "\n";
    }
    out << "End\n";
    if (!out) throw std::runtime_error(path + ": cannot write");
    *tets_out = cells.size();
}

}  // namespace

int main(int argc, char** argv) {
    std::string input, output;
    double spacing = 0.0;
    unsigned iterations = 3;
    CLI::App app{"CGAL 5.5 tetrahedral_isotropic_remeshing on a MEDIT tet mesh (bench peer)"};
    app.add_option("input", input, "MEDIT .mesh")->required();
    app.add_option("-o", output, "MEDIT .mesh")->required();
    app.add_option("--spacing", spacing, "target edge length")->required();
    app.add_option("--iterations", iterations, "CGAL's number_of_iterations");
    CLI11_PARSE(app, argc, argv);
    try {
        const Medit m = read_medit(input);
        Remeshing tr;
        std::vector<Remeshing::Vertex_handle> handles;
        if (!CGAL::build_triangulation<Remeshing, true>(tr, m.points, m.tets, m.triangles,
                                                        handles)) {
            throw std::runtime_error(input + ": CGAL could not build a triangulation of it");
        }
        const std::size_t tets_in = m.tets.size();
        const auto t0 = std::chrono::steady_clock::now();
        CGAL::tetrahedral_isotropic_remeshing(
            tr, spacing,
            CGAL::parameters::remesh_boundaries(false).number_of_iterations(iterations));
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::size_t tets_out = 0;
        write_medit(tr, output, &tets_out);
        nlohmann::json j;
        j["tool"] = "cgal_tetrahedral_isotropic_remeshing";
        j["seconds"] = seconds;
        j["iterations"] = iterations;
        j["tets_in"] = tets_in;
        j["tets_out"] = tets_out;
        j["surface_triangles"] = m.triangles.size();
        std::cout << j.dump() << "\n";
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_cgal_tet_remesh: %s\n", e.what());
        return 3;
    }
}

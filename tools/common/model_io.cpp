#include "model_io.h"

#include <algorithm>
#include <iostream>

namespace geomesh::tools {

Model read_input(const std::vector<std::string>& paths,
                 const std::string& format,
                 bool strict,
                 const CommonOptions& common,
                 nlohmann::json* repairs) {
    ReadOptions opt;
    if (!format.empty()) {
        opt.format = parse_format(format);
    } else if (std::find(paths.begin(), paths.end(), "-") != paths.end()) {
        throw UsageError("reading stdin ('-') needs --format");
    }
    opt.assemble.strict = strict;
    ReadReport rep;
    Model model = read_models(paths, opt, &rep);
    for (const std::string& w : rep.repairs.warnings) {
        warn(common, "warning: " + w);
    }
    if (repairs) {
        const AssembleReport& a = rep.repairs;
        *repairs = {{"welded_vertices", a.welded_vertices},
                    {"duplicate_nodes", a.duplicate_nodes},
                    {"degenerate_triangles", a.degenerate_triangles},
                    {"zero_area_triangles", a.zero_area_triangles},
                    {"duplicate_triangles", a.duplicate_triangles},
                    {"reoriented_triangles", a.reoriented_triangles},
                    {"split_vertices", a.split_vertices},
                    {"unused_points", a.unused_points},
                    {"warnings", a.warnings}};
    }
    return model;
}

void write_output(const Model& model,
                  const std::string& path,
                  const std::string& format,
                  bool binary) {
    WriteOptions opt;
    opt.binary = binary;
    if (!format.empty()) {
        opt.format = parse_format(format);
    } else if (path == "-") {
        throw UsageError("writing stdout ('-') needs --format");
    }
    write_model(model, path, opt);
}

nlohmann::json units_of(const Model& model) {
    const std::string& u = model.meta.units;
    return {{"length", u},
            {"area", u + "2"},
            {"volume", u + "3"},
            {"angle", "deg"},
            {"z", model.meta.z_positive_down ? "depth (positive down)" : "elevation (positive up)"},
            {"crs", model.meta.crs}};
}

nlohmann::json model_summary(const Model& model) {
    nlohmann::json surfaces = nlohmann::json::array();
    for (const Surface& s : model.surfaces) {
        surfaces.push_back({{"id", s.id},
                            {"name", s.name},
                            {"kind", std::string(to_string(s.kind))},
                            {"vertices", s.mesh.n_vertices()},
                            {"triangles", s.mesh.n_faces()}});
    }
    nlohmann::json regions = nlohmann::json::array();
    for (const Region& r : model.regions) {
        regions.push_back({{"id", r.id},
                           {"name", r.name},
                           {"sides", r.sides.size()},
                           {"universe", r.is_universe}});
    }
    return {{"name", model.meta.name},
            {"units", units_of(model)},
            {"surfaces", surfaces},
            {"nodes", number_nodes(model).points.size()},
            {"vertices", model.vertex_count()},
            {"triangles", model.face_count()},
            {"patches", model.patches.size()},
            {"regions", regions},
            {"tetrahedra", model.volume.tets.size()}};
}

}  // namespace geomesh::tools

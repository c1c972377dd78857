// gm-extend: gap closure (paper sec. 3.4, Algorithm 2): horizons that stop short of a fault or
// of the domain's faces by less than their tolerance are extended to them, ready for
// gm-intersect (issue 14).

#include "../common/cli.h"
#include "../common/model_io.h"
#include "geomesh/core/error.h"
#include "geomesh/extend.h"
#include "geomesh/intersect.h"
#include "geomesh/io/io.h"

using namespace geomesh;
using namespace geomesh::tools;

int main(int argc, char** argv) {
    CLI::App app{
        "gm-extend: extend the open edges of horizons that stop short of a fault or the domain "
        "by less than the tolerance (paper sec. 3.4), for gm-intersect",
        "gm-extend"};
    CommonOptions common;
    common.json_only_keys = {"tolerance_by"};
    std::vector<std::string> inputs;
    std::string output, format, fixed, kind;
    bool strict = false;
    ExtendParams params;
    IntersectParams domain;
    app.add_option("input", inputs, "input surfaces ('-' = stdin)")->required();
    app.add_option("-o,--output", output, "output file ('-' = stdout)")->required();
    app.add_option("--format", format, "format of '-'");
    app.add_option("--tolerance", params.tolerance,
                   "close proximity: open edges within it of a fixed surface are extended "
                   "[model units]; per surface name or kind in the config's tolerance_by")
        ->capture_default_str();
    app.add_option("--fixed", fixed,
                   "comma-separated names of surfaces kept as they are (faults always)");
    app.add_option("--kind", kind,
                   "surface kinds before the files' and the names': KIND:NAME,...;KIND:NAME "
                   "(fault or horizon)");
    add_switch(app, "extend-faults", params.extend_faults,
               "extend faults too (to other faults, the domain)");
    app.add_option("--corner-angle", params.corner_angle_deg,
                   "adjacent open edges turning more than this [deg] meet at a corner node")
        ->capture_default_str();
    app.add_option("--overshoot", params.overshoot,
                   "extend beyond the fixed surface by this fraction of the local edge length "
                   "(for gm-intersect --trim); 0 = exactly to it")
        ->capture_default_str();
    app.add_option("--box", domain.box,
                   "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX: the domain's faces are fixed");
    app.add_option("--polygon", domain.polygon,
                   "polygon file: the extruded polygon's faces are fixed");
    app.add_option("--top", domain.top, "with --polygon: top z")->capture_default_str();
    app.add_option("--bottom", domain.bottom, "with --polygon: bottom z")->capture_default_str();
    app.add_option("--spacing", domain.spacing,
                   "edge length of the domain's faces; 0 = median edge")
        ->capture_default_str();
    add_switch(app, "strict", strict, "refuse defective input");
    add_common_options(app, common);
    // The config's tolerance_by and --fixed into the parameters.
    auto complete = [&](ExtendParams& p) {
        if (common.json_only.contains("tolerance_by")) {
            const auto& t = common.json_only["tolerance_by"];
            if (!t.is_object())
                throw InvalidInput("tolerance_by: an object {name or kind: tolerance}");
            for (auto it = t.begin(); it != t.end(); ++it) {
                if (!it.value().is_number())
                    throw InvalidInput("tolerance_by: '" + it.key() + "' is not a number");
                p.tolerances[it.key()] = it.value().get<double>();
            }
        }
        std::string name;
        for (char c : fixed + ",") {
            if (c == ',') {
                if (!name.empty()) p.fixed.push_back(name);
                name.clear();
            } else {
                name += c;
            }
        }
    };
    common.validate = [&]() {
        ExtendParams p = params;
        complete(p);
        validate(p);
        if (!domain.box.empty() || !domain.polygon.empty()) make_domain(domain);
    };
    if (int rc = parse(app, common, argc, argv); rc >= 0) return rc;
    return run_tool(
        "gm-extend",
        [&]() {
            Domain dom;
            try {
                complete(params);
                validate(params);
                if (!domain.box.empty() || !domain.polygon.empty()) dom = make_domain(domain);
                if (output != "-") format_from_path(output);
            } catch (const InvalidInput& e) {
                throw UsageError(e.what());
            }
            nlohmann::json repairs;
            Model model = read_input(inputs, inputs.size() == 1 && inputs[0] == "-" ? format : "",
                                     strict, common, &repairs);
            assign_kinds(model, kind);
            double spacing = domain.spacing;
            Model bounds;
            if (dom.kind != Domain::Kind::none) {
                if (spacing <= 0.0) {
                    std::vector<double> len;
                    for (const Surface& s : model.surfaces)
                        for (auto e : s.mesh.edges()) len.push_back(s.mesh.calc_edge_length(e));
                    std::nth_element(len.begin(),
                                     len.begin() + static_cast<std::ptrdiff_t>(len.size() / 2),
                                     len.end());
                    spacing = len.empty() ? 1.0 : len[len.size() / 2];
                }
                bounds = bounding_surfaces(dom, spacing);
            }
            const ExtendReport r = extend_surfaces(model, bounds, params);
            for (const ExtendSurfaceReport& s : r.surfaces) {
                log(common, "gm-extend: " + s.name + ": " + std::to_string(s.open_edges) +
                                " open edges, " + std::to_string(s.nodes_extended) +
                                " nodes extended (" + std::to_string(s.strip_triangles) +
                                " triangles), " + std::to_string(s.left_open) + " left open");
            }
            write_output(model, output, output == "-" ? format : "", false);
            if (!common.report.empty()) {
                nlohmann::json j = to_json(r);
                j["tool"] = "gm-extend";
                j["version"] = version();
                j["inputs"] = inputs;
                j["output"] = output;
                j["model"] = model_summary(model);
                write_json(j, common.report);
            }
            return kExitOk;
        },
        &common);
}

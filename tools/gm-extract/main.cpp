// gm-extract: a velocity or label cube (GOCAD Voxet, raw cube with a JSON sidecar) to a
// conforming multi-region stair-case surface model (paper sec. 2), ready for gm-remesh or gm-tet.

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "../common/cli.h"
#include "../common/model_io.h"
#include "geomesh/core/error.h"
#include "geomesh/extract.h"
#include "geomesh/io/io.h"

using namespace geomesh;
using namespace geomesh::tools;

namespace {

std::array<std::int64_t, 3> parse_triple(const std::string& flag, const std::string& text) {
    std::array<std::int64_t, 3> out{};
    std::stringstream ss(text);
    std::string tok;
    std::size_t n = 0;
    while (std::getline(ss, tok, ',')) {
        try {
            std::size_t used = 0;
            const long long v = std::stoll(tok, &used);
            if (used != tok.size() || n >= 3) throw std::invalid_argument(tok);
            out[n++] = v;
        } catch (const std::exception&) {
            throw UsageError(flag + ": '" + text + "' is not three integers NX,NY,NZ");
        }
    }
    if (n == 1) out = {out[0], out[0], out[0]};
    if (n != 1 && n != 3)
        throw UsageError(flag + ": '" + text + "' is not three integers NX,NY,NZ");
    return out;
}

std::vector<double> parse_bounds(const std::string& text) {
    std::vector<double> out;
    std::stringstream ss(text);
    std::string tok;
    while (std::getline(ss, tok, ',')) {
        try {
            std::size_t used = 0;
            out.push_back(std::stod(tok, &used));
            if (used != tok.size()) throw std::invalid_argument(tok);
        } catch (const std::exception&) {
            throw UsageError("--ranges: '" + tok + "' is not a number (V0,V1,...,Vn)");
        }
    }
    return out;
}

// A large cube's extraction spends a third of its time faulting in fresh 4 KB pages (the
// classes, the stair case's arrays, the meshes), and again each time a large block freed to
// the system is allocated anew. glibc tunables, read at start-up only, fix both: transparent
// huge pages for the heap (glibc.malloc.hugetlb=1), and every block from the heap, kept
// there when freed (mmap_max=0, a high trim_threshold). So the tool starts itself again with
// them (once; not when GEOMESH_NO_HUGE_PAGES is set, and nothing changes where
// /proc/self/exe cannot be run). The output is the same either way (bench/RESULTS.md).
void use_huge_pages(char** argv) {
    if (std::getenv("GEOMESH_NO_HUGE_PAGES") != nullptr) return;
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    std::string t = tunables ? tunables : "";
    if (t.find("glibc.malloc.hugetlb") != std::string::npos) return;
    const std::string ours =
        "glibc.malloc.hugetlb=1:glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=4294967296";
    t = t.empty() ? ours : t + ":" + ours;
    if (::setenv("GLIBC_TUNABLES", t.c_str(), 1) != 0) return;
    std::fflush(nullptr);
    ::execv("/proc/self/exe", argv);
    ::unsetenv("GLIBC_TUNABLES");  // not run: go on as we are
    if (tunables) ::setenv("GLIBC_TUNABLES", tunables, 1);
}

}  // namespace

/// The config's ranges: the flag's string ("V0,V1,...", "" = none, as --print-config writes
/// it) or the structured list.
std::vector<Stratum> ranges_from_config(const nlohmann::json& j) {
    if (j.is_string()) {
        const std::string v = j.get<std::string>();
        return v.empty() ? std::vector<Stratum>{} : strata_from_bounds(parse_bounds(v));
    }
    return strata_from_json(j);
}

int main(int argc, char** argv) {
    CLI::App app{
        "gm-extract: classify the cells of a cube (SEG-Y, GOCAD Voxet .vo, raw cube with a "
        ".json sidecar) by value ranges or labels and write the stair-case surface model between "
        "the "
        "regions (paper sec. 2)",
        "gm-extract"};
    CommonOptions common;
    // In a config, "ranges" may also be the paper's tree of nested sub-ranges.
    common.json_only_keys = {"ranges"};
    std::string input, output, format, ranges, names, merge, thickness, separate = "discard";
    bool binary = false, strict = false;
    ExtractParams params;
    app.add_option("input", input,
                   "cube: SEG-Y .sgy/.segy, GOCAD Voxet .vo or a raw cube's .json sidecar")
        ->required();
    app.add_option("-o,--output", output, "output model ('-' = stdout)")->required();
    app.add_option("--format", format, "format of '-' (stdout)");
    app.add_option("--property", params.property, "property to classify (default: the only one)");
    CubeHeaderOptions cube_options;
    app.add_option("--z-scale", cube_options.z_scale,
                   "SEG-Y: model units per unit of the sample axis (ms for time, the file's "
                   "depth unit)")
        ->capture_default_str();
    app.add_option("--ranges", ranges, "V0,V1,...,Vn: n strata, stratum i = values in [Vi, Vi+1)");
    add_switch(app, "labels", params.labels, "each distinct integer value is its own region");
    app.add_option("--names", names,
                   "JSON file of region names by label ({\"7\": \"name\"} or a list of "
                   "{\"id\", \"name\"})");
    app.add_option("--min-cells", params.min_cells,
                   "a face-connected piece of fewer cells goes to the neighbour it shares most "
                   "faces with (small features, outside features, holes); 0 = off")
        ->capture_default_str();
    app.add_option("--merge", merge,
                   "NX,NY,NZ: merge blocks of cells into one (values averaged, labels by "
                   "majority) before anything else; default 1,1,1");
    app.add_option("--min-thickness", thickness,
                   "NX,NY,NZ: a piece whose longest run of cells along x (y, z) is shorter goes "
                   "to its neighbour, like a small one; default 1,1,1 (off)");
    add_switch(app, "remove-warts", params.remove_warts,
               "a cell attached to its region by one face only joins its neighbour");
    app.add_option("--separate", separate,
                   "regions touching only along an edge or at a corner: discard (a cell at the "
                   "contact joins its neighbour), duplicate (points doubled and moved inward by "
                   "--separation-offset), none (kept touching, linked)")
        ->capture_default_str();
    app.add_option("--separation-offset", params.separation_offset,
                   "duplicate: how far the doubled points move inward [model units]; 0 = a tenth "
                   "of the shortest cell step")
        ->capture_default_str();
    app.add_option("--smooth-iterations", params.smooth_iterations,
                   "dip/azimuth smoothing iterations; 0 = the stair case as it is")
        ->capture_default_str();
    app.add_option("--dip", params.dip_property,
                   "property holding the dip [deg] (with --azimuth); default: estimated from the "
                   "stair case");
    app.add_option("--azimuth", params.azimuth_property,
                   "property holding the azimuth of the dip direction [deg, clockwise from +y]");
    std::string classes_out;
    app.add_option("--classes-out", classes_out,
                   "also write the cleaned classes (region id per cell, 0 outside) as a raw "
                   "uint16 cube: FILE.json sidecar and FILE.raw");
    add_switch(app, "binary", binary, "binary STL/PLY output");
    add_switch(app, "strict", strict, "exit 5 when warnings are raised (e.g. NaN cells)");
    add_common_options(app, common);
    // What --print-config checks (without a selection: the defaults alone are printed).
    common.validate = [&]() {
        ExtractParams p = params;
        if (!ranges.empty()) {
            p.strata = strata_from_bounds(parse_bounds(ranges));
        } else if (common.json_only.contains("ranges")) {
            p.strata = ranges_from_config(common.json_only["ranges"]);
        }
        if (!merge.empty()) p.merge = parse_triple("--merge", merge);
        if (!thickness.empty()) p.min_thickness = parse_triple("--min-thickness", thickness);
        p.separate = parse_separation(separate);
        if (p.strata.empty() && !p.labels) p.labels = true;
        validate(p);
    };
    if (int rc = parse(app, common, argc, argv); rc >= 0) {
        return rc;
    }
    return run_tool(
        "gm-extract",
        [&]() {
            try {
                if (!ranges.empty()) {
                    params.strata = strata_from_bounds(parse_bounds(ranges));
                } else if (common.json_only.contains("ranges")) {
                    params.strata = ranges_from_config(common.json_only["ranges"]);
                }
                if (!names.empty()) {
                    std::ifstream in(names);
                    if (!in) throw UsageError("--names: cannot open " + names);
                    nlohmann::json j;
                    try {
                        j = nlohmann::json::parse(in);
                    } catch (const nlohmann::json::exception& e) {
                        throw UsageError("--names: " + names + " is not valid JSON (" + e.what() +
                                         ")");
                    }
                    params.label_names = label_names_from_json(j);
                }
                if (!merge.empty()) params.merge = parse_triple("--merge", merge);
                if (!thickness.empty())
                    params.min_thickness = parse_triple("--min-thickness", thickness);
                params.separate = parse_separation(separate);
                validate(params);
                if (output != "-") format_from_path(output);
            } catch (const InvalidInput& e) {
                throw UsageError(e.what());
            }
            const CubeHeader cube = read_cube_header(input, cube_options);
            if (cube.cells() >= 4'000'000) use_huge_pages(argv);
            log(common, "gm-extract: " + input + ": " + std::to_string(cube.dims[0]) + " x " +
                            std::to_string(cube.dims[1]) + " x " + std::to_string(cube.dims[2]) +
                            " cells");
            // Progress on stderr for large cubes: each phase at every tenth.
            if (!common.quiet && cube.cells() >= 20'000'000) {
                auto last = std::make_shared<std::pair<std::string, int>>("", -1);
                params.progress = [last](const std::string& phase, double fraction) {
                    const int tenth = static_cast<int>(fraction * 10.0);
                    if (phase == last->first && tenth == last->second) return;
                    *last = {phase, tenth};
                    std::fprintf(stderr, "gm-extract: %s %d%%\n", phase.c_str(), tenth * 10);
                };
            }
            std::vector<std::uint16_t> classes;
            if (!classes_out.empty()) params.classes_out = &classes;
            // The model lives until the process ends: the system takes its memory back at once,
            // where tearing down millions of mesh elements one by one takes a good part of a
            // second (still reachable, so no leak checker counts it).
            static Model* const kept = new Model;
            Model& model = *kept;
            ExtractReport r = extract_staircase(cube, params, model);
            if (!classes_out.empty()) {
                std::string raw = classes_out;
                if (raw.size() > 5 && raw.compare(raw.size() - 5, 5, ".json") == 0)
                    raw.resize(raw.size() - 5);
                raw += ".raw";
                const Vec3 o =
                    cube.origin + 0.5 * (static_cast<double>(params.merge[0] - 1) * cube.step[0] +
                                         static_cast<double>(params.merge[1] - 1) * cube.step[1] +
                                         static_cast<double>(params.merge[2] - 1) * cube.step[2]);
                for (int d = 0; d < 3; ++d) {
                    const Vec3& s = cube.step[static_cast<std::size_t>(d)];
                    if ((s[(d + 1) % 3] != 0.0) || (s[(d + 2) % 3] != 0.0)) {
                        throw UsageError(
                            "--classes-out: the cube's axes are not x, y, z (a sidecar "
                            "has axis-aligned spacing only)");
                    }
                }
                nlohmann::json side = {
                    {"dims", r.dims},
                    {"origin", {o[0], o[1], o[2]}},
                    {"spacing",
                     {static_cast<double>(params.merge[0]) * cube.step[0][0],
                      static_cast<double>(params.merge[1]) * cube.step[1][1],
                      static_cast<double>(params.merge[2]) * cube.step[2][2]}},
                    {"dtype", "uint16"},
                    {"endian", "little"},
                    {"order", "x-fastest"},
                    {"z_positive", cube.z_positive_down ? "down" : "up"},
                    {"properties", {{"region", std::filesystem::path(raw).filename().string()}}}};
                write_file_atomically(raw, [&](std::ostream& out) {
                    for (std::uint16_t c : classes) {
                        const char b[2] = {static_cast<char>(c & 0xff), static_cast<char>(c >> 8)};
                        out.write(b, 2);
                    }
                });
                write_file_atomically(classes_out,
                                      [&](std::ostream& out) { out << side.dump(2) << "\n"; });
            }
            for (const std::string& w : r.warnings) warn(common, "gm-extract: warning: " + w);
            const auto t_write = std::chrono::steady_clock::now();
            write_output(model, output, output == "-" ? format : "", binary);
            r.seconds_write =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t_write).count();
            log(common, "gm-extract: " + std::to_string(r.regions.size()) + " regions, " +
                            std::to_string(r.surfaces) + " surfaces, " +
                            std::to_string(r.triangles) + " triangles -> " + output);
            if (!common.report.empty()) {
                nlohmann::json j = to_json(r);
                j["tool"] = "gm-extract";
                j["version"] = version();
                j["input"] = input;
                j["output"] = output;
                j["model"] = model_summary(model);
                write_json(j, common.report);
            }
            return strict && !r.warnings.empty() ? kExitWarnings : kExitOk;
        },
        &common);
}

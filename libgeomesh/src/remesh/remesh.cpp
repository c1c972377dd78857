// Surface remeshing, paper sec. 4 and Algorithm 3: the public entry (remesh.h), its parameters
// and report. The remesher itself: remesher.h.

#include "geomesh/remesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <queue>
#include <set>
#include <tuple>
#include <type_traits>
#include <variant>

#include "geomesh/core/analysis.h"
#include "geomesh/core/checks.h"
#include "geomesh/core/error.h"
#include "geomesh/core/geometry.h"
#include "geomesh/core/predicates.h"
#include "geomesh/core/spatial_index.h"
#include "geomesh/core/topology_ops.h"
#include "geomesh/quality.h"
#include "remesh/remesher.h"

namespace geomesh {

// ---------------------------------------------------------------------------------------------
// Parameters

void validate(const RemeshParams& p) {
    validate(p.sizing);
    FeatureParams fp;
    fp.ridge_angle_deg = p.ridge_angle_deg;
    fp.corner_angle_deg = p.corner_angle_deg;
    validate(fp);
    if (p.iterations < 0 || p.iterations > 1000) {
        throw InvalidInput("iterations must be in [0, 1000]");
    }
    if (p.smooth_iterations < 0 || p.smooth_iterations > 1000) {
        throw InvalidInput("smooth_iterations must be in [0, 1000]");
    }
    if (!(p.relaxation > 0.0 && p.relaxation <= 1.0)) {
        throw InvalidInput("relaxation must be in (0, 1]");
    }
    if (!(p.max_deviation_rel >= 0.0 && std::isfinite(p.max_deviation_rel))) {
        throw InvalidInput("max_deviation_rel must be >= 0");
    }
    if (p.threads < 0 || p.threads > 1024) {
        throw InvalidInput("threads must be in [0, 1024]");
    }
    if (!(p.max_normal_change_deg > 0.0 && p.max_normal_change_deg <= 90.0)) {
        throw InvalidInput("max_normal_change_deg must be in (0, 90]");
    }
}

const std::vector<ParamField<RemeshParams>>& remesh_fields() {
    static const std::vector<ParamField<RemeshParams>> kFields = {
        {"ridge_angle_deg", &RemeshParams::ridge_angle_deg,
         "dihedral turn beyond which an edge is a ridge [deg]"},
        {"corner_angle_deg", &RemeshParams::corner_angle_deg,
         "turn of a curve beyond which a node is a corner [deg]"},
        {"iterations", &RemeshParams::iterations,
         "refinement/coarsening loops; 0 = from the initial edge lengths (Algorithm 3)"},
        {"smooth_iterations", &RemeshParams::smooth_iterations,
         "final loops of smoothing, split/collapse and swaps"},
        {"relaxation", &RemeshParams::relaxation, "fraction of the way to the smoothed position"},
        {"max_normal_change_deg", &RemeshParams::max_normal_change_deg,
         "largest face-normal turn an operation may cause [deg]"},
        {"check_intersections", &RemeshParams::check_intersections,
         "refuse every split, collapse, swap and move that would make faces intersect "
         "(exact)"},
        {"max_deviation_rel", &RemeshParams::max_deviation_rel,
         "Hausdorff guard: largest distance between the input (nodes, face centroids) and "
         "the result, as a fraction of the spacing; 0 = off"},
        {"certify", &RemeshParams::certify,
         "with the guard: prove the deviation at every point of the result and of the input, "
         "both ways, and mend where it is beyond (the report's deviation); false: the guard's "
         "samples only (faster)"},
        {"relax_mends", &RemeshParams::relax_mends,
         "with certify: the nodes its mends made or moved, and their neighbours, then "
         "smoothed, swapped and their short edges collapsed where that improves the angles "
         "or lengths and the deviation is proven there again; false: as mended"},
        {"threads", &RemeshParams::threads,
         "threads of the last pass, which proves the deviation at every point (0: one per "
         "core); the result does not depend on it"},
        {"check_every_operation", &RemeshParams::check_every_operation,
         "diagnosis: test the faces each operation changes exactly against the faces near "
         "them and report the operations that made a crossing (slow)"},
    };
    return kFields;
}

nlohmann::ordered_json to_json(const RemeshParams& p) {
    nlohmann::ordered_json j = to_json(p.sizing);
    const nlohmann::ordered_json own = params_to_json(p, remesh_fields());
    for (auto it = own.begin(); it != own.end(); ++it) {
        j[it.key()] = it.value();
    }
    return j;
}

void remesh_from_json(RemeshParams& p, const nlohmann::json& j) {
    std::vector<std::string> sizing_keys = {"surface_spacing", "sources"};
    for (const auto& f : sizing_fields()) sizing_keys.emplace_back(f.key);
    std::vector<std::string> remesh_keys;
    for (const auto& f : remesh_fields()) remesh_keys.emplace_back(f.key);
    sizing_from_json(p.sizing, j, remesh_keys);
    params_from_json(p, remesh_fields(), j, sizing_keys);
}

namespace {

// The report's keys and fields; a key "group/name" goes into the object "group".
struct ReportField {
    using R = RemeshReport;
    using Member = std::variant<std::size_t R::*,
                                bool R::*,
                                int R::*,
                                double R::*,
                                std::map<std::string, std::size_t> R::*,
                                std::string R::*,
                                std::vector<std::string> R::*,
                                std::vector<R::PoorTriangle> R::*>;
    const char* key;
    Member member;
};

nlohmann::ordered_json to_json(const RemeshReport::PoorTriangle& t) {
    return {{"surface", t.surface},
            {"at", {t.at[0], t.at[1], t.at[2]}},
            {"min_angle_deg", t.min_angle_deg},
            {"reason", t.reason},
            {"width", t.width},
            {"best_angle_deg", t.best_angle_deg}};
}

const std::vector<ReportField>& report_fields() {
    using R = RemeshReport;
    static const std::vector<ReportField> kFields = {
        {"input_triangles", &R::input_triangles},
        {"output_triangles", &R::output_triangles},
        {"iterations", &R::iterations},
        {"splits", &R::splits},
        {"collapses", &R::collapses},
        {"flips", &R::flips},
        {"moves", &R::moves},
        {"refused_collapses", &R::refused_collapses},
        {"refused_by_intersection", &R::refused_by_intersection},
        {"refused_by_intersection_by_operator", &R::refused_by_intersection_by_operator},
        {"refused_by_intersection_by_kind", &R::refused_by_intersection_by_kind},
        {"refused_splits_by_angle", &R::refused_splits_by_angle},
        {"refused_by_deviation", &R::refused_by_deviation},
        {"feature_edges", &R::feature_edges},
        {"corners", &R::corners},
        {"curves", &R::curves},
        {"below_15_deg_at_features", &R::below_15_at_features},
        {"below_15_deg_interior", &R::below_15_interior},
        {"below_10_deg_by_reason", &R::below_10_by_reason},
        {"below_10_deg_examples", &R::below_10_examples},
        {"max_spacing_ratio", &R::max_spacing_ratio},
        {"thickness/samples", &R::thickness_samples},
        {"thickness/limited", &R::thickness_limited},
        {"thickness/min_spacing", &R::thickness_min_spacing},
        {"thickness/thinnest", &R::thickness_thinnest},
        {"thickness/seconds", &R::thickness_seconds},
        {"hausdorff", &R::hausdorff},
        {"deviation/certified", &R::deviation_certified},
        {"deviation/repairs", &R::deviation_repairs},
        {"deviation/moves", &R::deviation_moves},
        {"deviation/relax_moves", &R::deviation_relax_moves},
        {"deviation/relax_flips", &R::deviation_relax_flips},
        {"deviation/relax_collapses", &R::deviation_relax_collapses},
        {"deviation/left", &R::deviation_left},
        {"deviation/bound", &R::deviation_bound},
        {"deviation/left_max", &R::deviation_left_max},
        {"deviation/left_examples", &R::deviation_left_examples},
        {"input_self_intersecting_pairs", &R::input_self_intersecting_pairs},
        {"self_intersecting_pairs", &R::self_intersecting_pairs},
        {"new_crossing_pairs", &R::new_crossing_pairs},
        {"new_crossing_examples", &R::new_crossing_examples},
        {"new_side_conflicts", &R::new_side_conflicts},
        {"new_side_conflict_examples", &R::new_side_conflict_examples},
        {"crossings_after_operation", &R::crossings_after_operation},
        {"first_crossings", &R::first_crossings},
        {"warnings", &R::warnings},
        {"timings/setup", &R::seconds_setup},
        {"timings/refine", &R::seconds_refine},
        {"timings/optimise", &R::seconds_optimise},
        {"timings/certify", &R::seconds_certify},
        {"timings/total", &R::seconds_total},
    };
    return kFields;
}

using remesh_detail::kLo;
using remesh_detail::min_angle_deg;
using remesh_detail::seconds_since;

// The triangles of the result below 10 degrees, each with the reason it stays (see
// RemeshReport::PoorTriangle): checked from the triangle and the curves alone.
void classify_poor_triangles(const Model& model, RemeshReport& rep) {
    constexpr double kPoor = 10.0;
    constexpr std::size_t kExamples = 20;
    const double deg = 180.0 / std::numbers::pi;
    for (const Surface& s : model.surfaces) {
        const TriMesh& mesh = s.mesh;
        for (auto f : mesh.faces()) {
            std::array<Vec3, 3> p;
            std::array<VertexHandle, 3> v;
            int k = 0;
            for (auto w : mesh.fv_range(f)) {
                v[static_cast<std::size_t>(k)] = w;
                p[static_cast<std::size_t>(k++)] = mesh.point(w);
            }
            const double angle = min_angle_deg(p[0], p[1], p[2]);
            if (!(angle < kPoor)) continue;
            RemeshReport::PoorTriangle t;
            t.surface = s.name;
            t.at = (p[0] + p[1] + p[2]) / 3.0;
            t.min_angle_deg = angle;
            t.reason = "not_forced";
            double h = 0.0;
            for (auto w : v) h = std::max(h, mesh.property(s.prop.spacing, w));
            const double lo = kLo * h;  // the shortest edge in the band
            auto flags = [&](VertexHandle w) { return mesh.property(s.prop.vertex_flags, w); };
            auto on_curve = [&](VertexHandle w) {
                return (flags(w) & (kVertexCorner | kVertexRidge)) != 0 ||
                       model.links.is_linked(mesh.property(s.prop.node, w));
            };
            const double area2 = OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm();
            auto feature_edge = [&](HalfedgeHandle he) {
                return (mesh.property(s.prop.edge_flags, mesh.edge_handle(he)) &
                        (kEdgeRidge | kEdgeCurve | kEdgeBoundary)) != 0;
            };
            // The smallest angle at a corner between two feature edges: the face alone fills the
            // sector between two curves meeting there, so that angle is the input's.
            for (auto he : mesh.fh_range(f)) {
                const HalfedgeHandle next = mesh.next_halfedge_handle(he);
                const VertexHandle o = mesh.to_vertex_handle(he);  // between he and next
                const Vec3 u = mesh.point(mesh.from_vertex_handle(he)) - mesh.point(o);
                const Vec3 w = mesh.point(mesh.to_vertex_handle(next)) - mesh.point(o);
                const double at =
                    std::atan2(OpenMesh::cross(u, w).norm(), OpenMesh::dot(u, w)) * deg;
                if ((flags(o) & kVertexCorner) && feature_edge(he) && feature_edge(next) &&
                    at <= angle + 1e-9) {
                    t.reason = "sharp_corner", t.best_angle_deg = at;
                }
            }
            for (auto he : mesh.fh_range(f)) {
                if (t.reason != "not_forced") break;
                if (!feature_edge(he)) continue;
                const EdgeHandle e = mesh.edge_handle(he);
                const VertexHandle a = mesh.from_vertex_handle(he), b = mesh.to_vertex_handle(he);
                const VertexHandle c = mesh.to_vertex_handle(mesh.next_halfedge_handle(he));
                const double len = (mesh.point(b) - mesh.point(a)).norm();
                if (!(len > 0.0) || !(h > 0.0)) continue;
                const bool corners = (flags(a) & kVertexCorner) && (flags(b) & kVertexCorner);
                const bool shortest = len <= (mesh.point(c) - mesh.point(a)).norm() &&
                                      len <= (mesh.point(c) - mesh.point(b)).norm();
                if (corners && shortest && len < 2.0 * lo) {
                    const double best = 2.0 * std::asin(len / (2.0 * lo)) * deg;
                    if (best < kPoor) {
                        t.reason = "short_curve", t.width = len, t.best_angle_deg = best;
                        break;
                    }
                }
                // The apex on another curve: the strip between the two.
                const int ce = mesh.property(s.prop.curve, e);
                bool other = on_curve(c);
                if (other && ce > 0) {
                    for (auto h2 : mesh.voh_range(c)) {
                        const EdgeHandle e2 = mesh.edge_handle(h2);
                        if (mesh.property(s.prop.curve, e2) == ce) other = false;  // the same
                    }
                }
                if (other) {
                    const double width = area2 / len;
                    const double best = std::atan(2.0 * width / lo) * deg;
                    if (best < kPoor) {
                        t.reason = "close_curves", t.width = width, t.best_angle_deg = best;
                        break;
                    }
                }
            }
            ++rep.below_10_by_reason[t.reason];
            rep.below_10_examples.push_back(t);
        }
    }
    std::stable_sort(
        rep.below_10_examples.begin(), rep.below_10_examples.end(),
        [](const auto& x, const auto& y) { return x.min_angle_deg < y.min_angle_deg; });
    if (rep.below_10_examples.size() > kExamples) rep.below_10_examples.resize(kExamples);
}

}  // namespace

nlohmann::ordered_json to_json(const RemeshReport& r) {
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    for (const ReportField& f : report_fields()) {
        const std::string key = f.key;
        const auto slash = key.find('/');
        nlohmann::ordered_json& at =
            slash == std::string::npos ? j[key] : j[key.substr(0, slash)][key.substr(slash + 1)];
        std::visit(
            [&](auto m) {
                using T = std::decay_t<decltype(r.*m)>;
                if constexpr (std::is_same_v<T, std::vector<RemeshReport::PoorTriangle>>) {
                    at = nlohmann::ordered_json::array();
                    for (const auto& t : r.*m) at.push_back(to_json(t));
                } else {
                    at = r.*m;
                }
            },
            f.member);
    }
    return j;
}

RemeshReport remesh(Model& model, const RemeshParams& params, const ProgressFn& progress) {
    validate(params);
    const auto t0 = std::chrono::steady_clock::now();
    RemeshReport rep;
    rep.input_triangles = model.face_count();
    const Model input = model;
    // Crossings are counted exactly on the whole model before and after: the operators refuse
    // to make new ones, and this count, not their bookkeeping, says whether they did.
    std::set<std::pair<int, int>> crossing;
    const auto input_pairs = self_intersecting_face_pairs(input);
    for (const auto& q : input_pairs) {
        crossing.emplace(static_cast<int>(std::min(q[0], q[2])),
                         static_cast<int>(std::max(q[0], q[2])));
    }
    rep.input_self_intersecting_pairs = input_pairs.size();
    remesh_detail::Remesher r(model, params, rep, progress, crossing);
    r.run();
    model.garbage_collection();
    GM_EXPENSIVE_CHECK(model_violations(model).empty());
    const auto output_pairs = self_intersecting_face_pairs(model);
    rep.self_intersecting_pairs = output_pairs.size();
    for (const auto& q : output_pairs) {
        const int a = static_cast<int>(std::min(q[0], q[2])),
                  b = static_cast<int>(std::max(q[0], q[2]));
        if (crossing.count({a, b})) continue;
        ++rep.new_crossing_pairs;
        if (rep.new_crossing_examples.size() < 5) {
            const Surface& sa = model.surfaces[q[0]];
            Vec3 c(0.0);
            for (auto v : sa.mesh.fv_range(FaceHandle(static_cast<int>(q[1]))))
                c += sa.mesh.point(v) / 3.0;
            char where[128];
            std::snprintf(where, sizeof where, "(%.3f, %.3f, %.3f)", c[0], c[1], c[2]);
            rep.new_crossing_examples.push_back("surface '" + sa.name + "' triangle " +
                                                std::to_string(q[1]) + " intersects surface '" +
                                                model.surfaces[q[2]].name + "' triangle " +
                                                std::to_string(q[3]) + " near " + where);
        }
    }
    // The regions against the geometry: every wedge around a shared edge faces one region,
    // unless the input already joined those two patch sides there.
    {
        std::set<std::array<std::pair<int, bool>, 2>> before;
        for (const auto& c : remesh_detail::side_conflicts(input)) before.insert(c.sides);
        for (const auto& c : remesh_detail::side_conflicts(model)) {
            if (before.count(c.sides)) continue;
            ++rep.new_side_conflicts;
            if (rep.new_side_conflict_examples.size() < 5) {
                char where[96];
                std::snprintf(where, sizeof where, "(%.3f, %.3f, %.3f)", c.at[0], c.at[1], c.at[2]);
                auto side = [&](int k) {
                    const std::pair<int, bool>& x = c.sides[static_cast<std::size_t>(k)];
                    return "the " + std::string(x.second ? "front" : "back") + " of patch " +
                           std::to_string(x.first) + " of surface '" +
                           model.surfaces[static_cast<std::size_t>(c.surfaces[k])].name + "'";
                };
                rep.new_side_conflict_examples.push_back("around an edge at " + std::string(where) +
                                                         ", " + side(0) + " and " + side(1) +
                                                         " face one wedge but name two regions");
            }
        }
        if (rep.new_side_conflicts > 0) {
            rep.warnings.push_back(std::to_string(rep.new_side_conflicts) +
                                   " wedges between surfaces whose sides name two regions, where "
                                   "the input's did not, e.g. " +
                                   rep.new_side_conflict_examples.front());
        }
    }
    if (rep.new_crossing_pairs > 0) {
        rep.warnings.push_back(std::to_string(rep.new_crossing_pairs) +
                               " intersecting triangle pairs between surfaces that did not "
                               "intersect in the input, e.g. " +
                               rep.new_crossing_examples.front());
    } else if (rep.self_intersecting_pairs > rep.input_self_intersecting_pairs) {
        // Only surfaces that crossed in the input cross here, but in more triangle pairs (finer
        // triangles along the same crossing, or a crossing that moved): said, not hidden.
        rep.warnings.push_back(
            std::to_string(rep.self_intersecting_pairs) +
            " intersecting triangle pairs, more than the input's " +
            std::to_string(rep.input_self_intersecting_pairs) +
            " (all between surfaces that already crossed in the input: run gm-intersect to make "
            "them conform)");
    }
    if (rep.deviation_left > 0) {
        // The last pass could not mend every place beyond the guard's tolerance: the result
        // keeps its proven bound, but not the one asked for; said, so that --strict refuses it.
        char text[160];
        std::snprintf(text, sizeof text,
                      "%zu places where the result and the input are farther apart than the "
                      "deviation tolerance (--max-deviation-rel), up to %.6g, e.g. ",
                      rep.deviation_left, rep.deviation_left_max);
        rep.warnings.push_back(text + (rep.deviation_left_examples.empty()
                                           ? std::string("(no example)")
                                           : rep.deviation_left_examples.front()));
    }
    rep.output_triangles = model.face_count();
    // Triangles below 15 degrees: forced by a boundary, ridge or corner (a node of the face lies
    // on one), or in the interior where nothing forces them.
    for (const Surface& s : model.surfaces) {
        for (auto f : s.mesh.faces()) {
            std::array<Vec3, 3> p;
            bool at_feature = false;
            int k = 0;
            for (auto v : s.mesh.fv_range(f)) {
                p[static_cast<std::size_t>(k++)] = s.mesh.point(v);
                at_feature =
                    at_feature ||
                    (s.mesh.property(s.prop.vertex_flags, v) & (kVertexCorner | kVertexRidge)) ||
                    model.links.is_linked(s.mesh.property(s.prop.node, v));
            }
            if (min_angle_deg(p[0], p[1], p[2]) < 15.0) {
                ++(at_feature ? rep.below_15_at_features : rep.below_15_interior);
            }
        }
    }
    classify_poor_triangles(model, rep);
    rep.seconds_total = seconds_since(t0);
    rep.hausdorff = hausdorff_distance(input, model);
    return rep;
}

}  // namespace geomesh

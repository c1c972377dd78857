#include "geomesh/core/checks.h"

#include <algorithm>
#include <set>

#include "geomesh/core/error.h"

namespace geomesh {

std::vector<std::string> model_violations(const Model& model, std::size_t max_messages) {
    std::vector<std::string> out;
    auto add = [&](std::string m) {
        if (out.size() < max_messages) {
            out.push_back(std::move(m));
        }
    };
    std::set<int> ids;
    for (const Surface& s : model.surfaces) {
        if (!ids.insert(s.id).second) {
            add("surface id " + std::to_string(s.id) + " used twice");
        }
    }
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        const TriMesh& m = s.mesh;
        for (auto f : m.faces()) {
            const int sid = m.property(s.prop.surface_id, f);
            if (sid != s.id) {
                add("surface '" + s.name + "', face " + std::to_string(f.idx()) + ": surface id " +
                    std::to_string(sid) + " instead of " + std::to_string(s.id));
            }
            const Patch* p = model.find_patch(m.property(s.prop.patch, f));
            if (!p || p->surface_id != s.id) {
                add("surface '" + s.name + "', face " + std::to_string(f.idx()) + ": patch " +
                    std::to_string(m.property(s.prop.patch, f)) +
                    " is not a patch of this surface");
            }
        }
        for (auto v : m.vertices()) {
            const int node = m.property(s.prop.node, v);
            const auto& refs = model.links.occurrences(node);
            if (std::find(refs.begin(), refs.end(), NodeRef{static_cast<int>(si), v}) ==
                refs.end()) {
                add("surface '" + s.name + "', vertex " + std::to_string(v.idx()) + ": node " +
                    std::to_string(node) + " does not list it");
                continue;
            }
            for (const NodeRef& r : refs) {
                const Surface& o = model.surfaces[static_cast<std::size_t>(r.surface)];
                if (o.mesh.status(r.vertex).deleted()) {
                    add("node " + std::to_string(node) + " lists a deleted vertex of '" + o.name +
                        "'");
                } else if (o.mesh.point(r.vertex) != m.point(v)) {
                    add("node " + std::to_string(node) + ": linked vertices of '" + s.name +
                        "' and '" + o.name + "' do not coincide");
                }
            }
        }
        for (auto e : m.edges()) {
            if (m.property(s.prop.edge_flags, e) & kEdgeCurve) {
                auto h = m.halfedge_handle(e, 0);
                const NodePair p = NodePair::make(m.property(s.prop.node, m.from_vertex_handle(h)),
                                                  m.property(s.prop.node, m.to_vertex_handle(h)));
                if (!model.links.shared_edges().count(p.key())) {
                    add("surface '" + s.name + "', edge " + std::to_string(e.idx()) +
                        ": flagged as a shared curve but held by no other surface");
                }
            }
        }
    }
    for (const auto& [key, refs] : model.links.shared_edges()) {
        const NodePair p{static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu)};
        for (const EdgeRef& r : refs) {
            const Surface& s = model.surfaces[static_cast<std::size_t>(r.surface)];
            if (s.mesh.status(r.edge).deleted()) {
                add("shared edge (" + std::to_string(p.a) + ", " + std::to_string(p.b) +
                    ") lists a deleted edge of '" + s.name + "'");
                continue;
            }
            auto h = s.mesh.halfedge_handle(r.edge, 0);
            const NodePair q =
                NodePair::make(s.mesh.property(s.prop.node, s.mesh.from_vertex_handle(h)),
                               s.mesh.property(s.prop.node, s.mesh.to_vertex_handle(h)));
            if (!(p == q)) {
                add("shared edge (" + std::to_string(p.a) + ", " + std::to_string(p.b) +
                    ") lists an edge of '" + s.name + "' with other nodes");
            }
        }
    }
    // The incremental index must agree with a fresh one.
    LinkLayer fresh;
    fresh.rebuild(model);
    if (fresh.shared_edges().size() != model.links.shared_edges().size()) {
        add("link index out of date: " + std::to_string(model.links.shared_edges().size()) +
            " shared edges indexed, " + std::to_string(fresh.shared_edges().size()) + " present");
    }
    return out;
}

void check_model(const Model& model) {
    const auto v = model_violations(model);
    if (!v.empty()) {
        std::string msg = "model invariants violated:";
        for (const std::string& m : v) {
            msg += "\n  " + m;
        }
        throw InvariantViolation(msg);
    }
}

}  // namespace geomesh

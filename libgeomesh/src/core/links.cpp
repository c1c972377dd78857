#include "geomesh/core/links.h"

#include <algorithm>
#include <map>
#include <set>

#include "geomesh/core/error.h"
#include "geomesh/core/model.h"

namespace geomesh {

namespace {
const std::vector<NodeRef> kNoRefs;

NodePair edge_nodes(const Surface& s, EdgeHandle e) {
    auto h = s.mesh.halfedge_handle(e, 0);
    return NodePair::make(s.mesh.property(s.prop.node, s.mesh.from_vertex_handle(h)),
                          s.mesh.property(s.prop.node, s.mesh.to_vertex_handle(h)));
}
}  // namespace

void LinkLayer::rebuild(const Model& model) {
    nodes_.clear();
    shared_.clear();
    // Sized once: occurrences counted first, each node's list allocated once.
    std::vector<std::uint32_t> count;
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        for (auto v : s.mesh.vertices()) {
            int node = s.mesh.property(s.prop.node, v);
            GM_CHECK(node >= 0, "surface '" + s.name + "', vertex " + std::to_string(v.idx()) +
                                    ": no node id");
            if (static_cast<std::size_t>(node) >= count.size()) {
                count.resize(std::max(static_cast<std::size_t>(node) + 1, 2 * count.size()), 0);
            }
            ++count[static_cast<std::size_t>(node)];
        }
    }
    std::size_t n_nodes = count.size();
    while (n_nodes > 0 && count[n_nodes - 1] == 0) --n_nodes;
    nodes_.resize(n_nodes);
    for (std::size_t n = 0; n < n_nodes; ++n) {
        if (count[n] > 0) nodes_[n].reserve(count[n]);
    }
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        for (auto v : s.mesh.vertices()) {
            const int node = s.mesh.property(s.prop.node, v);
            nodes_[static_cast<std::size_t>(node)].push_back(NodeRef{static_cast<int>(si), v});
        }
    }
    // Shared edges: edges of which both nodes are linked, held more than once.
    std::unordered_map<std::uint64_t, std::vector<EdgeRef>> candidates;
    std::vector<std::uint8_t> linked;  // per vertex of one surface: its node is linked
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        linked.assign(s.mesh.n_vertices(), 0);
        for (auto v : s.mesh.vertices()) {
            linked[static_cast<std::size_t>(v.idx())] = is_linked(s.mesh.property(s.prop.node, v));
        }
        for (auto e : s.mesh.edges()) {
            const auto h = s.mesh.halfedge_handle(e, 0);
            if (!linked[static_cast<std::size_t>(s.mesh.from_vertex_handle(h).idx())] ||
                !linked[static_cast<std::size_t>(s.mesh.to_vertex_handle(h).idx())]) {
                continue;
            }
            candidates[edge_nodes(s, e).key()].push_back(EdgeRef{static_cast<int>(si), e});
        }
    }
    for (auto& [key, refs] : candidates) {
        if (refs.size() > 1) {
            shared_.emplace(key, std::move(refs));
        }
    }
}

int LinkLayer::new_node() {
    nodes_.emplace_back();
    return static_cast<int>(nodes_.size()) - 1;
}

const std::vector<NodeRef>& LinkLayer::occurrences(int node) const {
    if (node < 0 || static_cast<std::size_t>(node) >= nodes_.size()) {
        return kNoRefs;
    }
    return nodes_[static_cast<std::size_t>(node)];
}

std::vector<EdgeRef> LinkLayer::edge_occurrences(const Model& model, NodePair e) const {
    auto it = shared_.find(e.key());
    if (it != shared_.end()) {
        return it->second;
    }
    // Held once at most: look for it around an occurrence of a.
    std::vector<EdgeRef> out;
    for (const NodeRef& r : occurrences(e.a)) {
        const Surface& s = model.surfaces[static_cast<std::size_t>(r.surface)];
        for (auto h : s.mesh.voh_range(r.vertex)) {
            if (s.mesh.property(s.prop.node, h.to()) == e.b) {
                out.push_back(EdgeRef{r.surface, h.edge()});
            }
        }
    }
    return out;
}

int LinkLayer::fan_size(const Model& model, NodePair e) const {
    int n = 0;
    for (const EdgeRef& r : edge_occurrences(model, e)) {
        const Surface& s = model.surfaces[static_cast<std::size_t>(r.surface)];
        n += s.mesh.is_boundary(r.edge) ? 1 : 2;
    }
    return n;
}

std::vector<NodePair> LinkLayer::non_manifold_edges(const Model& model) const {
    std::vector<NodePair> out;
    for (const auto& [key, refs] : shared_) {
        NodePair p{static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu)};
        if (fan_size(model, p) > 2) {
            out.push_back(p);
        }
    }
    std::sort(out.begin(), out.end(),
              [](const NodePair& x, const NodePair& y) { return x.key() < y.key(); });
    return out;
}

std::vector<Curve> LinkLayer::curves(const Model& model) const {
    // Signature of each shared edge: the sorted surfaces that hold it.
    struct Info {
        std::vector<int> surfaces;
        int fan = 0;
    };
    std::map<std::uint64_t, Info> edges;  // ordered: deterministic
    std::map<int, std::vector<std::uint64_t>> at_node;
    for (const auto& [key, refs] : shared_) {
        Info info;
        for (const EdgeRef& r : refs) {
            info.surfaces.push_back(r.surface);
        }
        std::sort(info.surfaces.begin(), info.surfaces.end());
        NodePair p{static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu)};
        info.fan = fan_size(model, p);
        edges.emplace(key, std::move(info));
        at_node[p.a].push_back(key);
        at_node[p.b].push_back(key);
    }
    auto is_break = [&](int node) {
        const auto& incident = at_node[node];
        if (incident.size() != 2) {
            return true;
        }
        return edges[incident[0]].surfaces != edges[incident[1]].surfaces;
    };
    std::set<std::uint64_t> used;
    std::vector<Curve> out;
    auto walk = [&](int start, std::uint64_t first) {
        Curve c;
        c.surfaces = edges[first].surfaces;
        c.fan = edges[first].fan;
        c.nodes.push_back(start);
        int node = start;
        std::uint64_t key = first;
        while (true) {
            used.insert(key);
            NodePair p{static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu)};
            int next = p.a == node ? p.b : p.a;
            c.nodes.push_back(next);
            node = next;
            if (node == start) {
                c.closed = true;
                break;
            }
            if (is_break(node)) {
                break;
            }
            const auto& incident = at_node[node];
            std::uint64_t nk = incident[0] == key ? incident[1] : incident[0];
            if (used.count(nk)) {
                break;
            }
            key = nk;
        }
        out.push_back(std::move(c));
    };
    // Open curves start at break nodes; what remains are closed loops.
    for (const auto& [node, incident] : at_node) {
        if (!is_break(node)) {
            continue;
        }
        std::vector<std::uint64_t> sorted = incident;
        std::sort(sorted.begin(), sorted.end());
        for (std::uint64_t key : sorted) {
            if (!used.count(key)) {
                walk(node, key);
            }
        }
    }
    for (const auto& [key, info] : edges) {
        if (!used.count(key)) {
            walk(static_cast<int>(key >> 32), key);
        }
    }
    return out;
}

void LinkLayer::add_occurrence(int node, NodeRef ref) {
    GM_CHECK(node >= 0, "negative node id");
    if (static_cast<std::size_t>(node) >= nodes_.size()) {
        nodes_.resize(static_cast<std::size_t>(node) + 1);
    }
    nodes_[static_cast<std::size_t>(node)].push_back(ref);
}

void LinkLayer::remove_occurrence(int node, NodeRef ref) {
    if (node < 0 || static_cast<std::size_t>(node) >= nodes_.size()) {
        return;
    }
    auto& v = nodes_[static_cast<std::size_t>(node)];
    v.erase(std::remove(v.begin(), v.end(), ref), v.end());
}

void LinkLayer::add_edge_occurrence(NodePair e, EdgeRef ref) { shared_[e.key()].push_back(ref); }

void LinkLayer::remove_edge_occurrence(NodePair e, EdgeRef ref) {
    auto it = shared_.find(e.key());
    if (it == shared_.end()) {
        return;
    }
    auto& v = it->second;
    v.erase(std::remove(v.begin(), v.end(), ref), v.end());
    if (v.size() < 2) {
        shared_.erase(it);
    }
}

}  // namespace geomesh

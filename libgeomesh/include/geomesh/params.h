#pragma once
/// \file params.h
/// One field table per Params struct (STYLE.md sec. 2): key, member and help text. JSON input
/// and output, the tools' command-line flags and their --help are generated from it. An unknown
/// JSON key is an error; a missing key keeps its default.

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>
#include <vector>

#include "geomesh/core/error.h"

namespace geomesh {

template <class P>
struct ParamField {
    using Member = std::variant<double P::*, int P::*, bool P::*, std::string P::*>;
    const char* key;  ///< snake_case JSON key; the flag is its kebab-case version
    Member member;
    const char* help;  ///< meaning, unit, range
};

/// JSON object of every field of `p` (deterministic order: the table's).
template <class P>
nlohmann::ordered_json params_to_json(const P& p, const std::vector<ParamField<P>>& table) {
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    for (const auto& f : table) {
        std::visit([&](auto m) { j[f.key] = p.*m; }, f.member);
    }
    return j;
}

/// Sets the fields named in `j`; \throws InvalidInput for an unknown key or a wrong type.
/// Keys in `extra` are skipped (structured keys the caller reads itself).
template <class P>
void params_from_json(P& p,
                      const std::vector<ParamField<P>>& table,
                      const nlohmann::json& j,
                      const std::vector<std::string>& extra = {}) {
    if (!j.is_object()) {
        throw InvalidInput("parameters must be a JSON object");
    }
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool known = false;
        for (const std::string& e : extra) {
            known = known || e == it.key();
        }
        for (const auto& f : table) {
            if (it.key() != f.key) {
                continue;
            }
            known = true;
            try {
                std::visit(
                    [&](auto m) {
                        using T = std::remove_reference_t<decltype(p.*m)>;
                        p.*m = it.value().template get<T>();
                    },
                    f.member);
            } catch (const nlohmann::json::exception&) {
                throw InvalidInput("parameter '" + it.key() + "' has the wrong type");
            }
        }
        if (!known) {
            throw InvalidInput("unknown parameter '" + it.key() + "'");
        }
    }
}

}  // namespace geomesh

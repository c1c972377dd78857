#pragma once
// Small helpers shared by the writers: exact, shortest round-trip number formatting and
// name sanitising for formats with restricted identifiers.

#include <charconv>
#include <string>
#include <string_view>

namespace geomesh::detail {

/// Shortest text that reads back to exactly `v` (std::to_chars round trip).
inline void append_double(std::string& out, double v) {
    char buf[32];
    auto [p, ec] = std::to_chars(buf, buf + sizeof(buf), v);
    out.append(buf, p);
}

inline std::string fmt(double v) {
    std::string s;
    append_double(s, v);
    return s;
}

/// Letters, digits, '_', '-' and '.' kept; anything else becomes '_'. Never empty.
inline std::string sanitize_name(std::string_view name) {
    std::string out;
    for (char c : name) {
        const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                        c == '_' || c == '-' || c == '.';
        out.push_back(ok ? c : '_');
    }
    if (out.empty()) {
        out = "unnamed";
    }
    return out;
}

}  // namespace geomesh::detail

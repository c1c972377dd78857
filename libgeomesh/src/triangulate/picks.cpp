// Pick readers (see triangulate.h): CSV/XYZ text, GOCAD VSet/PointSet, Irap RMS points.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "geomesh/core/error.h"
#include "geomesh/triangulate.h"
#include "io/text_reader.h"

namespace geomesh {

namespace {

std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string trim(const std::string& s) {
    std::size_t a = 0, b = s.size();
    while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
    return s.substr(a, b - a);
}

std::vector<std::string> split(const std::string& line, char delim) {
    std::vector<std::string> out;
    if (delim == ' ') {
        std::istringstream ss(line);
        for (std::string t; ss >> t;) out.push_back(t);
        return out;
    }
    std::string cur;
    for (char c : line) {
        if (c == delim) {
            out.push_back(trim(cur));
            cur.clear();
        } else {
            cur += c;
        }
    }
    out.push_back(trim(cur));
    return out;
}

bool number(const std::string& t, double& v) {
    if (t.empty()) return false;
    char* end = nullptr;
    v = std::strtod(t.c_str(), &end);
    return end == t.c_str() + t.size();
}

std::string where(const std::string& path, std::size_t line) {
    return path + ":" + std::to_string(line);
}

Vec3 checked(const std::string& path, std::size_t line, double x, double y, double z) {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        throw InvalidInput(where(path, line) + ": a pick with a coordinate that is not finite");
    }
    return Vec3(x, y, z);
}

std::vector<PickSet> by_value(const std::string& path,
                              const std::map<std::string, std::vector<Vec3>>& groups) {
    const std::string stem = std::filesystem::path(path).stem().string();
    std::vector<PickSet> out;
    for (const auto& [value, pts] : groups) {
        PickSet s;
        s.name = groups.size() == 1 ? stem : stem + "_" + value;
        s.source = path;
        s.points = pts;
        out.push_back(std::move(s));
    }
    return out;
}

std::vector<PickSet> read_text(const std::string& path,
                               std::istream& in,
                               const std::string& split_by) {
    std::string line;
    std::size_t n = 0;
    char delim = 0;
    int cx = 0, cy = 1, cz = 2, cs = -1;
    std::vector<std::string> header;
    std::map<std::string, std::vector<Vec3>> groups;
    detail::LineReader reader(in, path);  // lines bounded in length
    while (reader.next(line)) {
        n = reader.line_no();
        if (!line.empty() && line.back() == '\r') line.pop_back();
        const std::string t = trim(line);
        if (t.empty() || t[0] == '#') continue;
        if (delim == 0) {
            delim = t.find(';') != std::string::npos    ? ';'
                    : t.find(',') != std::string::npos  ? ','
                    : t.find('\t') != std::string::npos ? '\t'
                                                        : ' ';
            const auto cols = split(t, delim);
            double v;
            if (!number(cols[0], v)) {
                header = cols;
                cx = cy = cz = -1;
                for (std::size_t c = 0; c < cols.size(); ++c) {
                    const std::string h = lower(cols[c]);
                    if (h == "x") cx = static_cast<int>(c);
                    if (h == "y") cy = static_cast<int>(c);
                    if (h == "z") cz = static_cast<int>(c);
                }
                if (cx < 0 || cy < 0 || cz < 0) {
                    std::string names;
                    for (const auto& c : cols) names += (names.empty() ? "" : ", ") + c;
                    throw InvalidInput(where(path, n) + ": no X, Y and Z columns in the header (" +
                                       names + ")");
                }
                const std::string want = split_by.empty() ? "strati" : lower(split_by);
                for (std::size_t c = 0; c < cols.size(); ++c) {
                    if (split_by != "-" && lower(cols[c]) == want) cs = static_cast<int>(c);
                }
                if (cs < 0 && !split_by.empty() && split_by != "-") {
                    throw InvalidInput(path + ": --split-by: no column '" + split_by +
                                       "' in the header");
                }
                continue;
            }
        }
        const auto cols = split(t, delim);
        const int need = std::max({cx, cy, cz, cs}) + 1;
        if (static_cast<int>(cols.size()) < need) {
            throw InvalidInput(where(path, n) + ": " + std::to_string(cols.size()) + " columns, " +
                               std::to_string(need) + " expected");
        }
        double x, y, z;
        if (!number(cols[static_cast<std::size_t>(cx)], x) ||
            !number(cols[static_cast<std::size_t>(cy)], y) ||
            !number(cols[static_cast<std::size_t>(cz)], z)) {
            throw InvalidInput(where(path, n) + ": '" + t.substr(0, 60) +
                               "': X, Y, Z are not numbers");
        }
        if (x == 999.0 && y == 999.0 && z == 999.0) continue;  // Irap's separators
        groups[cs >= 0 ? cols[static_cast<std::size_t>(cs)] : std::string()].push_back(
            checked(path, n, x, y, z));
    }
    if (groups.empty()) throw InvalidInput(path + ": no picks");
    return by_value(path, groups);
}

std::vector<PickSet> read_vset(const std::string& path, std::istream& in) {
    std::string line, name = std::filesystem::path(path).stem().string();
    std::size_t n = 0;
    std::vector<Vec3> pts;
    bool in_header = false;
    detail::LineReader reader(in, path);
    while (reader.next(line)) {
        n = reader.line_no();
        std::istringstream ss(line);
        std::string key;
        ss >> key;
        if (key == "HEADER") in_header = true;
        if (in_header && key.rfind("name:", 0) == 0) name = trim(line.substr(line.find(':') + 1));
        if (key == "}") in_header = false;
        if (key == "VRTX" || key == "PVRTX" || key == "PATOM" || key == "ATOM") {
            if (key == "ATOM" || key == "PATOM") continue;  // references to earlier vertices
            long long id;
            double x, y, z;
            if (!(ss >> id >> x >> y >> z)) {
                throw InvalidInput(where(path, n) + ": a " + key + " line without id x y z");
            }
            pts.push_back(checked(path, n, x, y, z));
        }
    }
    if (pts.empty()) throw InvalidInput(path + ": no VRTX/PVRTX picks");
    return {PickSet{name, path, pts}};
}

}  // namespace

std::vector<PickSet> read_picks(const std::string& path, const std::string& split_by) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path + ": cannot open");
    const std::string ext = lower(std::filesystem::path(path).extension().string());
    if (ext == ".vs" || ext == ".pl" || ext == ".pts") {
        std::string first;
        detail::LineReader(in, path).next(first);
        in.clear();
        in.seekg(0);
        if (first.rfind("GOCAD", 0) == 0) return read_vset(path, in);
    }
    return read_text(path, in, split_by);
}

}  // namespace geomesh

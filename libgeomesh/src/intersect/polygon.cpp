// The polygon of `--polygon`: text (x y [z] per line) or RMS/Irap .pol. Apart from the
// intersection code so that the readers can be fuzzed without it.

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "geomesh/core/error.h"
#include "geomesh/intersect.h"
#include "io/text_reader.h"

namespace geomesh {

std::vector<std::array<double, 2>> read_polygon(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw InvalidInput("cannot open the polygon file '" + path + "'");
    std::vector<std::array<double, 2>> pts;
    std::string line;
    std::size_t no = 0;
    detail::LineReader reader(in, path);  // lines bounded in length
    while (reader.next(line)) {
        no = reader.line_no();
        const auto hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        for (char& c : line) {
            if (c == ',' || c == ';' || c == '\t' || c == '\r') c = ' ';
        }
        std::istringstream ls(line);
        std::vector<double> v;
        std::string tok;
        while (ls >> tok) {
            try {
                std::size_t used = 0;
                v.push_back(std::stod(tok, &used));
                if (used != tok.size()) throw std::invalid_argument(tok);
            } catch (const std::exception&) {
                throw InvalidInput(path + ":" + std::to_string(no) + ": '" + tok +
                                   "' is not a number");
            }
        }
        if (v.empty()) continue;
        if (v.size() < 2 || v.size() > 3) {
            throw InvalidInput(path + ":" + std::to_string(no) +
                               ": expected 'x y' or 'x y z', got " + std::to_string(v.size()) +
                               " values");
        }
        if (v[0] == 999.0 && v[1] == 999.0) break;  // RMS/Irap end of polygon
        if (!std::isfinite(v[0]) || !std::isfinite(v[1])) {
            throw InvalidInput(path + ":" + std::to_string(no) + ": non-finite coordinate");
        }
        pts.push_back({v[0], v[1]});
    }
    if (pts.size() > 1 && pts.front() == pts.back()) pts.pop_back();  // closed by repetition
    if (pts.size() < 3) {
        throw InvalidInput(path + ": a polygon needs at least 3 distinct points, got " +
                           std::to_string(pts.size()));
    }
    return pts;
}

}  // namespace geomesh

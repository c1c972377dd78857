// GOCAD TSurf (.ts) and Model3d (.ml) reading and writing.
//
// A file is a sequence of objects, each opened by `GOCAD <Type> <version>` and closed by `END`.
// TSurf objects become RawSurfaces (one RawPatch per TFACE part); every other object type (SGrid,
// VSet, Well, PLine, Voxet, ...) is skipped up to its END. A Model3d object (the header of a .ml
// file) names the TFACE parts of the surfaces and the regions they bound; the TSurf objects that
// follow in the same file carry the geometry.
//
// Region side sign convention (determined on the RINGMesh models, see gocad_test.cpp): in
// ringmesh-models/modelA1.ml the six box surfaces (TFACE 4..21) enclose a positive signed volume,
// sum over triangles of dot(a, cross(b, c)) / 6 = +7.762e11 m^3 = 16240 x 9400 x 5085 m, so their
// normals point outwards, into the universe; and REGION Universe lists every box part with '-'.
// Inside, Region_3 (between Top, z = -3247, and h1, z ~ -1650) lists h1 as '-1' and Top as '+21':
// h1's normals point to -z, towards Region_3; Top's normals point away from it. In modelA1, A2 and
// A4 (where the universe mixes both signs) every universe side agrees: a '-' side has its normals
// pointing out of the model. Hence
//     '-' : the region lies on the side the normals point to   (RegionSide::front = true)
//     '+' : the region lies on the back side                    (RegionSide::front = false)
// write_ml writes the same convention.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <locale>
#include <map>
#include <ostream>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "format_util.h"
#include "geomesh/core/error.h"
#include "geomesh/io/io.h"
#include "text_reader.h"

namespace geomesh {

namespace {

using detail::LineReader;
using detail::parse_double;
using detail::parse_int;
using detail::split;
using detail::trim;

constexpr long long kMaxId = std::numeric_limits<std::int32_t>::max();
constexpr std::size_t kMaxAttributes = 4096;  // distinct property columns per file
constexpr long long kMaxComponents = 1024;    // property components per TSurf (GOCAD uses a few)

// LineReader with one line of push-back. The line number stays right: a pushed-back line is
// the last one read, which is what LineReader::line_no() reports.
class Lines {
public:
    Lines(std::istream& in, const std::string& source) : reader_(in, source) {}

    bool next(std::string& line) {
        if (has_pending_) {
            has_pending_ = false;
            line = std::move(pending_);
            return true;
        }
        return reader_.next(line);
    }
    void unget(std::string line) {
        pending_ = std::move(line);
        has_pending_ = true;
    }
    const LineReader& reader() const { return reader_; }
    std::size_t line_no() const { return reader_.line_no(); }
    const std::string& source() const { return reader_.source(); }
    [[noreturn]] void fail(const std::string& message) const { reader_.fail(message); }
    // Error about an earlier line (deferred checks such as Model3d references).
    [[noreturn]] void fail_at(std::size_t line, const std::string& message) const {
        throw IoError(source() + ":" + std::to_string(line) + ": " + message);
    }

private:
    LineReader reader_;
    std::string pending_;
    bool has_pending_ = false;
};

bool is_keyword(std::string_view token, std::string_view keyword) {
    return token.size() == keyword.size() && detail::starts_with_ci(token, keyword);
}

// Splits on blanks, keeping "quoted strings" as one token (quotes removed, inner blanks
// trimmed: GOCAD writes NAME " Pdgm_Epic Local" and PROPERTIES " default property").
std::vector<std::string> quoted_tokens(std::string_view line) {
    std::vector<std::string> out;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) {
            ++i;
        }
        if (i >= line.size()) {
            break;
        }
        if (line[i] == '"') {
            const std::size_t close = line.find('"', i + 1);
            const std::size_t end = close == std::string_view::npos ? line.size() : close;
            out.emplace_back(trim(line.substr(i + 1, end - i - 1)));
            i = close == std::string_view::npos ? line.size() : close + 1;
        } else {
            std::size_t j = i;
            while (j < line.size() && line[j] != ' ' && line[j] != '\t') {
                ++j;
            }
            out.emplace_back(line.substr(i, j - i));
            i = j;
        }
    }
    return out;
}

// The text after the first token, trimmed, with surrounding quotes removed.
std::string rest_of_line(std::string_view line) {
    line = trim(line);
    std::size_t i = 0;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') {
        ++i;
    }
    std::string_view rest = trim(line.substr(i));
    if (rest.size() >= 2 && rest.front() == '"' && rest.back() == '"') {
        rest = trim(rest.substr(1, rest.size() - 2));
    }
    return std::string(rest);
}

// The text after the first `n` tokens, trimmed (names that may hold blanks end a line).
std::string after_tokens(std::string_view line, std::size_t n) {
    std::size_t i = 0;
    for (std::size_t k = 0; k < n; ++k) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) {
            ++i;
        }
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') {
            ++i;
        }
    }
    return std::string(trim(line.substr(std::min(i, line.size()))));
}

bool ends_with_brace(std::string_view line, char brace) {
    line = trim(line);
    return !line.empty() && line.back() == brace;
}

// Reads a `KEY {` ... `}` block whose first line is `first`; returns its `key: value` pairs.
// A one-line block (`HEADER {name:x}`) is accepted.
std::vector<std::pair<std::string, std::string>> read_block(Lines& lines,
                                                            const std::string& first,
                                                            const std::string& object) {
    std::vector<std::pair<std::string, std::string>> pairs;
    auto add = [&pairs](std::string_view text) {
        text = trim(text);
        const std::size_t colon = text.find(':');
        if (colon != std::string_view::npos) {
            pairs.emplace_back(std::string(trim(text.substr(0, colon))),
                               std::string(trim(text.substr(colon + 1))));
        }
    };
    const std::size_t start = lines.line_no();
    const std::size_t open = first.find('{');
    std::string_view after = std::string_view(first).substr(open + 1);
    const std::size_t close_on_first = after.find('}');
    if (close_on_first != std::string_view::npos) {
        add(after.substr(0, close_on_first));
        return pairs;
    }
    add(after);
    std::string line;
    while (lines.next(line)) {
        const std::size_t close = line.find('}');
        if (close != std::string::npos) {
            add(std::string_view(line).substr(0, close));
            return pairs;
        }
        add(line);
    }
    lines.fail("unexpected end of file in the block opened at line " + std::to_string(start) +
               " of " + object + " (missing '}')");
}

// Parses GOCAD_ORIGINAL_COORDINATE_SYSTEM ... END_ORIGINAL_COORDINATE_SYSTEM into `meta` when
// `apply` (the first block of the file wins; later ones are read and dropped).
void read_crs(Lines& lines, ModelMetadata& meta, bool apply, const std::string& object) {
    const std::size_t start = lines.line_no();
    std::string line;
    while (lines.next(line)) {
        const auto tokens = quoted_tokens(line);
        if (tokens.empty()) {
            continue;
        }
        const std::string key = detail::to_upper(tokens[0]);
        if (key == "END_ORIGINAL_COORDINATE_SYSTEM") {
            return;
        }
        if (key == "END" || key == "GOCAD") {
            lines.fail("coordinate system block opened at line " + std::to_string(start) + " of " +
                       object + " is not closed by END_ORIGINAL_COORDINATE_SYSTEM");
        }
        if (!apply) {
            continue;
        }
        if (key == "NAME") {
            meta.crs = rest_of_line(line);
        } else if (key == "AXIS_NAME" && tokens.size() >= 2) {
            meta.axis_names.assign(tokens.begin() + 1, tokens.end());
        } else if (key == "AXIS_UNIT" && tokens.size() >= 2) {
            meta.units = tokens[1];
        } else if (key == "ZPOSITIVE" && tokens.size() >= 2) {
            meta.z_positive_down = is_keyword(tokens[1], "DEPTH");
        }
    }
    lines.fail("unexpected end of file in the coordinate system block opened at line " +
               std::to_string(start) + " of " + object);
}

// Per-file parsing state.
struct Parser {
    Parser(Lines& l, RawModel& r) : lines(l), raw(r) {}

    Lines& lines;
    RawModel& raw;
    bool have_crs = false;

    // One header TFACE of a Model3d: the k-th part (`ordinal`) of surface `surface`.
    struct HeaderTface {
        long long id = 0;
        std::string type;
        std::string surface;
        std::size_t ordinal = 0;
        std::size_t line = 0;
    };
    struct HeaderRegion {
        Region region;
        std::vector<long long> signed_ids;
        std::size_t line = 0;
    };
    bool is_model3d = false;
    std::vector<std::pair<std::string, std::size_t>> header_tsurfs;  // name, line
    std::vector<HeaderTface> header_tfaces;
    std::vector<HeaderRegion> header_regions;

    // Per TSurf object: the names it goes by and its patches, for the Model3d mapping.
    struct SurfaceParts {
        std::string name;
        std::string model_list_name;
        std::vector<int> patches;  // RawPatch indices in TFACE order
    };
    std::vector<SurfaceParts> parts;

    std::string object_name(const std::string& type, std::size_t line) const {
        return "GOCAD " + type + " object at line " + std::to_string(line);
    }

    // Appends a point with `values` for the attributes `names`, extending every attribute column
    // (NaN where the point's surface does not have the attribute).
    int add_point(const Vec3& p,
                  const std::vector<std::string>& names,
                  const std::vector<double>& values) {
        const std::size_t index = raw.points.size();
        raw.points.push_back(p);
        for (std::size_t k = 0; k < names.size(); ++k) {
            auto [it, inserted] = raw.point_attributes.try_emplace(names[k]);
            if (inserted) {
                it->second.assign(index, std::numeric_limits<double>::quiet_NaN());
            }
        }
        for (auto& [name, column] : raw.point_attributes) {
            // names are few (GOCAD files declare a handful); a linear search keeps it simple.
            const auto pos = std::find(names.begin(), names.end(), name);
            column.push_back(pos == names.end()
                                 ? std::numeric_limits<double>::quiet_NaN()
                                 : values[static_cast<std::size_t>(pos - names.begin())]);
        }
        return static_cast<int>(index);
    }

    void read_tsurf(std::size_t start);
    void read_model3d(std::size_t start);
    void skip_object(const std::string& type, std::size_t start);
    void resolve_model3d();
};

void Parser::skip_object(const std::string& type, std::size_t start) {
    const std::string object = object_name(type, start);
    std::string line;
    while (lines.next(line)) {
        const auto tokens = split(line);
        if (tokens.empty()) {
            continue;
        }
        if (is_keyword(tokens[0], "END")) {
            return;
        }
        if (is_keyword(tokens[0], "GOCAD")) {
            lines.fail("a new GOCAD object starts before the END of the " + object);
        }
        if (ends_with_brace(line, '{') && line.find('}') == std::string::npos) {
            read_block(lines, line, object);
        }
    }
    lines.fail("unexpected end of file in the " + object + " (missing END)");
}

void Parser::read_tsurf(std::size_t start) {
    RawSurface surf;
    SurfaceParts names;
    std::string object = object_name("TSurf", start);
    std::unordered_map<long long, int> vertex;  // GOCAD vertex id -> RawModel point index

    // Declared properties (PROPERTIES / ESIZES / NO_DATA_VALUES), frozen at the first PVRTX.
    std::vector<std::string> prop_names;
    std::vector<long long> prop_sizes;
    std::vector<double> no_data;
    std::vector<std::string> columns;  // expanded component names
    std::vector<double> column_fill;   // value for VRTX lines (no data)
    bool props_frozen = false;
    std::vector<double> values;

    auto freeze_props = [&]() {
        if (props_frozen) {
            return;
        }
        props_frozen = true;
        long long total = 0;
        for (std::size_t k = 0; k < prop_names.size(); ++k) {
            total += k < prop_sizes.size() ? prop_sizes[k] : 1;
        }
        // Each component is a column over every point of the file: bound them before allocating.
        if (total > kMaxComponents) {
            lines.fail("the " + object + " declares " + std::to_string(total) +
                       " property components (at most " + std::to_string(kMaxComponents) + ")");
        }
        for (std::size_t k = 0; k < prop_names.size(); ++k) {
            const long long n = k < prop_sizes.size() ? prop_sizes[k] : 1;
            const double fill =
                k < no_data.size() ? no_data[k] : std::numeric_limits<double>::quiet_NaN();
            if (n == 1) {
                columns.push_back(prop_names[k]);
                column_fill.push_back(fill);
            } else {
                for (long long c = 0; c < n; ++c) {
                    columns.push_back(prop_names[k] + "_" + std::to_string(c));
                    column_fill.push_back(fill);
                }
            }
        }
        std::size_t fresh = 0;
        for (const std::string& c : columns) {
            fresh += raw.point_attributes.count(c) ? 0 : 1;
        }
        if (raw.point_attributes.size() + fresh > kMaxAttributes) {
            lines.fail("more than " + std::to_string(kMaxAttributes) +
                       " distinct vertex properties in the file");
        }
        surf.attribute_names = columns;
    };

    auto vertex_id = [&](std::string_view token, const char* what) {
        return parse_int(token, lines.reader(), what, 0, kMaxId);
    };
    auto existing = [&](std::string_view token, const char* what) {
        const long long id = vertex_id(token, what);
        auto it = vertex.find(id);
        if (it == vertex.end()) {
            lines.fail(std::string(what) + " " + std::to_string(id) + " is not a vertex of the " +
                       object);
        }
        return it->second;
    };
    auto define = [&](long long id, int point) {
        if (!vertex.emplace(id, point).second) {
            lines.fail("vertex id " + std::to_string(id) + " defined twice in the " + object);
        }
    };
    int current_patch = -1;
    auto new_patch = [&]() {
        current_patch = static_cast<int>(raw.patches.size());
        raw.patches.push_back(RawPatch{});
        names.patches.push_back(current_patch);
    };

    std::string line;
    bool closed = false;
    while (lines.next(line)) {
        const auto tokens = split(line);
        if (tokens.empty() || tokens[0].front() == '#') {
            continue;
        }
        const std::string_view key = tokens[0];
        if (key == "VRTX" || key == "PVRTX") {
            freeze_props();
            const bool with_props = key == "PVRTX";
            const std::size_t need = 5 + (with_props ? columns.size() : 0);
            if (tokens.size() < need) {
                lines.fail(std::string(key) + " needs an id, x y z" +
                           (with_props
                                ? " and " + std::to_string(columns.size()) + " property values"
                                : std::string()) +
                           ", found " + std::to_string(tokens.size() - 1) + " values");
            }
            const long long id = vertex_id(tokens[1], "vertex id");
            const Vec3 p(parse_double(tokens[2], lines.reader(), "x"),
                         parse_double(tokens[3], lines.reader(), "y"),
                         parse_double(tokens[4], lines.reader(), "z"));
            values.clear();
            for (std::size_t k = 0; k < columns.size(); ++k) {
                values.push_back(with_props
                                     ? parse_double(tokens[5 + k], lines.reader(), "property value")
                                     : column_fill[k]);
            }
            define(id, add_point(p, columns, values));
        } else if (key == "ATOM" || key == "PATOM") {
            if (tokens.size() < 3) {
                lines.fail(std::string(key) + " needs a new vertex id and an existing vertex id");
            }
            const long long id = vertex_id(tokens[1], "vertex id");
            define(id, existing(tokens[2], "ATOM target vertex"));
        } else if (key == "TRGL") {
            if (tokens.size() != 4) {
                lines.fail("TRGL needs exactly 3 vertex ids, found " +
                           std::to_string(tokens.size() - 1));
            }
            if (current_patch < 0) {
                new_patch();  // triangles before any TFACE: an implicit part
            }
            surf.triangles.push_back({existing(tokens[1], "TRGL vertex"),
                                      existing(tokens[2], "TRGL vertex"),
                                      existing(tokens[3], "TRGL vertex")});
            surf.triangle_patch.push_back(current_patch);
            surf.triangle_line.push_back(lines.line_no());
        } else if (key == "TFACE") {
            new_patch();
        } else if (key == "BSTONE") {
            // Corners are recomputed by analysis; only check the reference.
            if (tokens.size() < 2) {
                lines.fail("BSTONE needs a vertex id");
            }
            existing(tokens[1], "BSTONE vertex");
        } else if (key == "BORDER") {
            if (tokens.size() < 4) {
                lines.fail("BORDER needs an id and two vertex ids");
            }
            vertex_id(tokens[1], "BORDER id");
            existing(tokens[2], "BORDER vertex");
            existing(tokens[3], "BORDER vertex");
        } else if (key == "END") {
            closed = true;
            break;
        } else if (is_keyword(key, "GOCAD")) {
            lines.fail("a new GOCAD object starts before the END of the " + object);
        } else if (key == "HEADER") {
            if (line.find('{') == std::string::npos) {
                continue;
            }
            for (const auto& [k, v] : read_block(lines, line, object)) {
                if (k == "name") {
                    names.name = v;
                } else if (k == "name_in_model_list") {
                    names.model_list_name = v;
                }
            }
            if (!names.name.empty()) {
                object = "TSurf '" + names.name + "' (line " + std::to_string(start) + ")";
            }
        } else if (key == "GOCAD_ORIGINAL_COORDINATE_SYSTEM") {
            read_crs(lines, raw.meta, !have_crs, object);
            have_crs = true;
        } else if (key == "GEOLOGICAL_TYPE") {
            const std::string type = rest_of_line(line);
            surf.info["gocad_type"] = type;
            surf.kind = surface_kind_from_string(type);
        } else if (key == "GEOLOGICAL_FEATURE") {
            surf.info["gocad_feature"] = rest_of_line(line);
        } else if (key == "STRATIGRAPHIC_POSITION") {
            surf.info["gocad_stratigraphic_position"] = rest_of_line(line);
        } else if (key == "PROPERTIES" || key == "ESIZES" || key == "NO_DATA_VALUES") {
            if (props_frozen) {
                lines.fail(std::string(key) + " after the first vertex of the " + object);
            }
            const auto q = quoted_tokens(line);
            if (key == "PROPERTIES") {
                prop_names.assign(q.begin() + 1, q.end());
                for (std::size_t k = 0; k < prop_names.size(); ++k) {
                    if (prop_names[k].empty() ||
                        std::find(prop_names.begin(), prop_names.begin() + static_cast<long>(k),
                                  prop_names[k]) != prop_names.begin() + static_cast<long>(k)) {
                        lines.fail("PROPERTIES: empty or repeated property name '" + prop_names[k] +
                                   "'");
                    }
                }
            } else if (key == "ESIZES") {
                prop_sizes.clear();
                for (std::size_t k = 1; k < q.size(); ++k) {
                    prop_sizes.push_back(
                        parse_int(q[k], lines.reader(), "ESIZES entry", 1, kMaxComponents));
                }
            } else {
                no_data.clear();
                for (std::size_t k = 1; k < q.size(); ++k) {
                    no_data.push_back(parse_double(q[k], lines.reader(), "NO_DATA_VALUES entry"));
                }
            }
            if (!prop_names.empty() && !prop_sizes.empty() &&
                prop_sizes.size() != prop_names.size()) {
                lines.fail("ESIZES lists " + std::to_string(prop_sizes.size()) + " sizes for " +
                           std::to_string(prop_names.size()) + " PROPERTIES");
            }
        } else if (ends_with_brace(line, '{')) {
            read_block(lines, line, object);  // PROPERTY_CLASS_HEADER and the like
        }
        // Any other keyword (PROPERTY_CLASSES, UNITS, SEG, ...) carries nothing geomesh keeps.
    }
    if (!closed) {
        lines.fail("unexpected end of file in the " + object + " (missing END)");
    }
    surf.name = names.name;
    parts.push_back(std::move(names));
    raw.surfaces.push_back(std::move(surf));
}

void Parser::read_model3d(std::size_t start) {
    if (is_model3d) {
        lines.fail("a second GOCAD Model3d object in one file");
    }
    is_model3d = true;
    const std::string object = object_name("Model3d", start);
    std::map<std::string, std::size_t> ordinal_of_surface;
    std::set<long long> ids;

    // Reads signed ids up to the terminating 0 (over as many lines as it takes).
    auto read_id_list = [&](std::vector<long long>* out, const std::string& what) {
        const std::size_t list_start = lines.line_no();
        std::string line;
        while (lines.next(line)) {
            for (std::string_view t : split(line)) {
                const long long v = parse_int(t, lines.reader(), what.c_str(), -kMaxId, kMaxId);
                if (v == 0) {
                    return;
                }
                if (out) {
                    out->push_back(v);
                }
            }
        }
        lines.fail("unexpected end of file in the " + what + " list opened at line " +
                   std::to_string(list_start) + " (missing the terminating 0)");
    };
    auto is_number = [](std::string_view t) {
        return !t.empty() && (std::isdigit(static_cast<unsigned char>(t.front())) ||
                              t.front() == '-' || t.front() == '+' || t.front() == '.');
    };

    std::string line;
    while (lines.next(line)) {
        const auto tokens = split(line);
        if (tokens.empty() || tokens[0].front() == '#') {
            continue;
        }
        const std::string_view key = tokens[0];
        if (key == "END") {
            return;
        }
        if (is_keyword(key, "GOCAD")) {
            lines.fail("a new GOCAD object starts before the END of the " + object);
        }
        if (key == "HEADER") {
            if (line.find('{') == std::string::npos) {
                continue;
            }
            for (const auto& [k, v] : read_block(lines, line, object)) {
                if (k == "name") {
                    raw.meta.name = v;
                }
            }
        } else if (key == "GOCAD_ORIGINAL_COORDINATE_SYSTEM") {
            read_crs(lines, raw.meta, !have_crs, object);
            have_crs = true;
        } else if (key == "TSURF") {
            header_tsurfs.emplace_back(after_tokens(line, 1), lines.line_no());
        } else if (key == "TFACE") {
            if (tokens.size() < 4) {
                lines.fail("Model3d TFACE needs an id, a type and a surface name");
            }
            HeaderTface tf;
            tf.id = parse_int(tokens[1], lines.reader(), "TFACE id", 1, kMaxId);
            if (!ids.insert(tf.id).second) {
                lines.fail("TFACE id " + std::to_string(tf.id) + " used twice");
            }
            tf.type = std::string(tokens[2]);
            tf.surface = after_tokens(line, 3);
            tf.ordinal = ordinal_of_surface[tf.surface]++;
            tf.line = lines.line_no();
            header_tfaces.push_back(std::move(tf));
            // Up to three orientation key points follow; they are checked, not kept.
            for (int k = 0; k < 3; ++k) {
                if (!lines.next(line)) {
                    break;
                }
                const auto p = split(line);
                if (p.empty() || !is_number(p[0])) {
                    lines.unget(std::move(line));
                    break;
                }
                if (p.size() != 3) {
                    lines.fail("a TFACE key point needs 3 coordinates, found " +
                               std::to_string(p.size()));
                }
                for (std::string_view c : p) {
                    parse_double(c, lines.reader(), "key point coordinate");
                }
            }
        } else if (key == "REGION") {
            if (tokens.size() < 3) {
                lines.fail("REGION needs an id and a name");
            }
            HeaderRegion hr;
            hr.line = lines.line_no();
            const long long id = parse_int(tokens[1], lines.reader(), "REGION id", 1, kMaxId);
            if (!ids.insert(id).second) {
                lines.fail("REGION id " + std::to_string(id) + " used twice");
            }
            hr.region.id = static_cast<int>(id);
            hr.region.name = after_tokens(line, 2);
            hr.region.is_universe = detail::to_upper(hr.region.name) == "UNIVERSE";
            read_id_list(&hr.signed_ids, "REGION '" + hr.region.name + "'");
            header_regions.push_back(std::move(hr));
        } else if (key == "LAYER" || key == "SURFACE" || key == "FAULT_BLOCK" || key == "CONTACT") {
            // Groupings of regions and TFACEs: consumed, not kept.
            read_id_list(nullptr, std::string(key));
        } else if (ends_with_brace(line, '{')) {
            read_block(lines, line, object);
        }
    }
    lines.fail("unexpected end of file in the " + object + " (missing END)");
}

void Parser::resolve_model3d() {
    auto find_surface = [&](const std::string& name) -> const SurfaceParts* {
        for (const SurfaceParts& p : parts) {
            if (p.name == name) {
                return &p;
            }
        }
        for (const SurfaceParts& p : parts) {
            if (p.model_list_name == name) {
                return &p;
            }
        }
        return nullptr;
    };
    for (const auto& [name, line] : header_tsurfs) {
        if (!find_surface(name)) {
            lines.fail_at(line,
                          "the Model3d lists TSurf '" + name + "', which the file never defines");
        }
    }
    std::unordered_map<long long, int> patch_of_tface;
    for (const HeaderTface& tf : header_tfaces) {
        const SurfaceParts* s = find_surface(tf.surface);
        if (!s) {
            lines.fail_at(tf.line, "TFACE " + std::to_string(tf.id) + " refers to TSurf '" +
                                       tf.surface + "', which the file never defines");
        }
        if (tf.ordinal >= s->patches.size()) {
            lines.fail_at(tf.line, "TFACE " + std::to_string(tf.id) + " is part " +
                                       std::to_string(tf.ordinal + 1) + " of TSurf '" + tf.surface +
                                       "', which has only " + std::to_string(s->patches.size()) +
                                       " TFACE parts");
        }
        const int p = s->patches[tf.ordinal];
        raw.patches[static_cast<std::size_t>(p)].id = static_cast<int>(tf.id);
        raw.patches[static_cast<std::size_t>(p)].name = tf.type;
        patch_of_tface[tf.id] = p;
    }
    for (HeaderRegion& hr : header_regions) {
        for (long long signed_id : hr.signed_ids) {
            auto it = patch_of_tface.find(signed_id < 0 ? -signed_id : signed_id);
            if (it == patch_of_tface.end()) {
                lines.fail_at(hr.line, "REGION '" + hr.region.name + "' names TFACE " +
                                           std::to_string(signed_id < 0 ? -signed_id : signed_id) +
                                           ", which the Model3d does not define");
            }
            // '-': the region is on the side the normals point to (see the file comment).
            hr.region.sides.push_back(RegionSide{it->second, signed_id < 0});
        }
        raw.regions.push_back(std::move(hr.region));
    }
}

std::string file_stem(const std::string& source) {
    if (source.empty() || source == "-") {
        return {};
    }
    return std::filesystem::path(source).stem().string();
}

}  // namespace

RawModel parse_gocad(std::istream& in, const std::string& source) {
    RawModel raw;
    raw.source = source;
    raw.indexed_nodes = true;
    Lines lines(in, source);
    Parser parser(lines, raw);

    std::string line;
    bool any = false;
    while (lines.next(line)) {
        const auto tokens = split(line);
        if (tokens.empty() || tokens[0].front() == '#') {
            continue;
        }
        if (!is_keyword(tokens[0], "GOCAD") || tokens.size() < 2) {
            if (!any) {
                lines.fail("not a GOCAD file (expected 'GOCAD <type> <version>')");
            }
            lines.fail("expected 'GOCAD <type> <version>' to start an object, found '" +
                       std::string(tokens[0]) + "'");
        }
        any = true;
        const std::size_t start = lines.line_no();
        const std::string type(tokens[1]);
        if (is_keyword(type, "TSURF")) {
            parser.read_tsurf(start);
        } else if (is_keyword(type, "MODEL3D")) {
            parser.read_model3d(start);
        } else {
            parser.skip_object(type, start);
        }
    }
    if (!any) {
        throw IoError(source + ": not a GOCAD file (empty)");
    }
    if (raw.surfaces.empty()) {
        throw IoError(source + ": no GOCAD TSurf object in the file");
    }
    if (parser.is_model3d) {
        parser.resolve_model3d();
    } else {
        raw.meta.name = file_stem(source);
    }

    // Unique surface names: unnamed surfaces take the file stem, duplicates a _2, _3 suffix.
    std::set<std::string> used;
    const std::string stem = file_stem(source);
    for (RawSurface& s : raw.surfaces) {
        if (s.name.empty()) {
            s.name = stem.empty() ? "surface" : stem;
        }
        if (used.insert(s.name).second) {
            continue;
        }
        for (int k = 2;; ++k) {
            std::string candidate = s.name + "_" + std::to_string(k);
            if (used.insert(candidate).second) {
                s.name = std::move(candidate);
                break;
            }
        }
    }
    return raw;
}

// ------------------------------------------------------------------------------------------------
// Writers

namespace {

// A token GOCAD reads back as one word: quoted when it holds blanks or is empty.
std::string word(const std::string& s) {
    if (s.empty() || s.find_first_of(" \t") != std::string::npos) {
        std::string t = s;
        std::replace(t.begin(), t.end(), '"', '\'');
        return "\"" + t + "\"";
    }
    return s;
}

// A name on a line of its own (HEADER name:, REGION and TSURF names): no line breaks.
std::string one_line(std::string s) {
    std::replace(s.begin(), s.end(), '\n', ' ');
    std::replace(s.begin(), s.end(), '\r', ' ');
    return s;
}

std::string gocad_type(const Surface& s) {
    auto it = s.info.find("gocad_type");
    if (it != s.info.end() && !it->second.empty()) {
        return it->second;
    }
    switch (s.kind) {
        case SurfaceKind::horizon:
            return "top";
        case SurfaceKind::fault:
            return "fault";
        case SurfaceKind::boundary:
            return "boundary";
        default:
            return {};
    }
}

void write_crs(const ModelMetadata& meta, std::ostream& out) {
    out << "GOCAD_ORIGINAL_COORDINATE_SYSTEM\n";
    if (!meta.crs.empty()) {
        out << "NAME " << word(one_line(meta.crs)) << "\n";
    }
    out << "AXIS_NAME";
    for (const std::string& a : meta.axis_names) {
        out << " " << word(one_line(a));
    }
    out << "\nAXIS_UNIT";
    const std::string unit = word(one_line(meta.units.empty() ? "m" : meta.units));
    out << " " << unit << " " << unit << " " << unit << "\n";
    out << "ZPOSITIVE " << (meta.z_positive_down ? "Depth" : "Elevation") << "\n";
    out << "END_ORIGINAL_COORDINATE_SYSTEM\n";
}

// One surface laid out for writing: its parts (faces by ascending patch id) and vertex order.
struct SurfaceLayout {
    std::vector<std::pair<int, std::vector<FaceHandle>>> parts;  // patch id, faces
};

SurfaceLayout layout(const Surface& s) {
    std::map<int, std::vector<FaceHandle>> by_patch;
    for (FaceHandle f : s.mesh.faces()) {
        by_patch[s.mesh.property(s.prop.patch, f)].push_back(f);
    }
    SurfaceLayout l;
    for (auto& [p, faces] : by_patch) {
        l.parts.emplace_back(p, std::move(faces));
    }
    return l;
}

void write_tsurf(const Surface& s,
                 const SurfaceLayout& l,
                 const ModelMetadata& meta,
                 std::ostream& out) {
    out << "GOCAD TSurf 1\nHEADER {\nname: " << one_line(s.name) << "\n}\n";
    write_crs(meta, out);
    if (auto it = s.info.find("gocad_feature"); it != s.info.end() && !it->second.empty()) {
        out << "GEOLOGICAL_FEATURE " << one_line(it->second) << "\n";
    }
    if (const std::string type = gocad_type(s); !type.empty()) {
        out << "GEOLOGICAL_TYPE " << one_line(type) << "\n";
    }
    if (auto it = s.info.find("gocad_stratigraphic_position");
        it != s.info.end() && !it->second.empty()) {
        out << "STRATIGRAPHIC_POSITION " << one_line(it->second) << "\n";
    }

    std::vector<std::string> attr_names;
    std::vector<OpenMesh::VPropHandleT<double>> attr;
    for (const std::string& name : s.vertex_attributes) {
        auto h = s.find_attribute(name);
        if (h.is_valid()) {
            attr_names.push_back(name);
            attr.push_back(h);
        }
    }
    constexpr double kNoData = -99999.0;
    if (!attr.empty()) {
        out << "PROPERTIES";
        for (const std::string& n : attr_names) {
            out << " " << word(one_line(n));
        }
        out << "\nNO_DATA_VALUES";
        for (std::size_t k = 0; k < attr.size(); ++k) {
            out << " " << kNoData;
        }
        out << "\nESIZES";
        for (std::size_t k = 0; k < attr.size(); ++k) {
            out << " 1";
        }
        out << "\n";
    }

    // Vertex ids 1..n in order of first use; a vertex shared by several parts is written once,
    // in the first part that uses it, and referenced by the TRGLs of the later ones.
    std::vector<int> id(s.mesh.n_vertices(), 0);
    int next_id = 1;
    // The node and triangle lines go through a buffer (shortest round-trip numbers, no stream
    // formatting per number), written out in blocks.
    std::string buf;
    buf.reserve(1 << 20);
    auto flush = [&](bool force) {
        if (force || buf.size() >= (1u << 20)) {
            out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
            buf.clear();
        }
    };
    for (const auto& [patch, faces] : l.parts) {
        buf += "TFACE\n";
        for (FaceHandle f : faces) {
            for (VertexHandle v : s.mesh.fv_range(f)) {
                int& vid = id[static_cast<std::size_t>(v.idx())];
                if (vid != 0) {
                    continue;
                }
                vid = next_id++;
                buf += attr.empty() ? "VRTX " : "PVRTX ";
                buf += std::to_string(vid);
                buf += ' ';
                detail::append_point(buf, s.mesh.point(v));
                for (const auto& h : attr) {
                    const double value = s.mesh.property(h, v);
                    buf += ' ';
                    detail::append_double(buf, std::isfinite(value) ? value : kNoData);
                }
                buf += '\n';
                flush(false);
            }
        }
        for (FaceHandle f : faces) {
            buf += "TRGL";
            for (VertexHandle v : s.mesh.fv_range(f)) {
                buf += ' ';
                buf += std::to_string(id[static_cast<std::size_t>(v.idx())]);
            }
            buf += '\n';
            flush(false);
        }
    }
    flush(true);
    out << "END\n";
}

// Stream state for exact, locale-independent numbers; restored on scope exit.
class NumberFormat {
public:
    explicit NumberFormat(std::ostream& out) : out_(out), saved_(nullptr) {
        saved_.copyfmt(out);
        out.imbue(std::locale::classic());
        out << std::setprecision(std::numeric_limits<double>::max_digits10);
        out.unsetf(std::ios::floatfield);
    }
    ~NumberFormat() { out_.copyfmt(saved_); }
    NumberFormat(const NumberFormat&) = delete;
    NumberFormat& operator=(const NumberFormat&) = delete;

private:
    std::ostream& out_;
    std::ios saved_;
};

void check_stream(std::ostream& out, const char* what) {
    if (!out) {
        throw IoError(std::string("write error while writing ") + what);
    }
}

}  // namespace

void write_ts(const Model& model, std::ostream& out) {
    NumberFormat format(out);
    for (const Surface& s : model.surfaces) {
        write_tsurf(s, layout(s), model.meta, out);
    }
    check_stream(out, "a GOCAD TSurf file");
}

void write_ml(const Model& model, std::ostream& out) {
    NumberFormat format(out);
    std::vector<SurfaceLayout> layouts;
    layouts.reserve(model.surfaces.size());
    for (const Surface& s : model.surfaces) {
        layouts.push_back(layout(s));
    }

    out << "GOCAD Model3d 1\nHEADER {\nname: " << one_line(model.meta.name) << "\n}\n";
    write_crs(model.meta, out);
    for (const Surface& s : model.surfaces) {
        out << "TSURF " << one_line(s.name) << "\n";
    }
    // TFACE ids 1..P in surface then patch order; REGION ids follow (GOCAD numbers both in one
    // sequence).
    std::map<int, int> tface_of_patch;
    int next_id = 1;
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        const Surface& s = model.surfaces[si];
        const std::string surface_type = gocad_type(s);
        for (const auto& [patch, faces] : layouts[si].parts) {
            const int tface = next_id++;
            tface_of_patch.emplace(patch, tface);
            std::string type;
            if (const Patch* p = model.find_patch(patch);
                p && !p->name.empty() && p->name.find_first_of(" \t\r\n") == std::string::npos) {
                type = p->name;
            } else {
                type = surface_type.empty() ? "none" : surface_type;
                if (type.find_first_of(" \t\r\n") != std::string::npos) {
                    type = "none";
                }
            }
            out << "TFACE " << tface << " " << type << " " << one_line(s.name) << "\n";
            for (VertexHandle v : s.mesh.fv_range(faces.front())) {
                const Vec3& p = s.mesh.point(v);
                out << "  " << p[0] << " " << p[1] << " " << p[2] << "\n";
            }
        }
    }
    for (const Region& r : model.regions) {
        const int id = next_id++;
        std::string name = r.is_universe ? "Universe" : one_line(r.name);
        if (name.empty() || name.find_first_not_of(" \t") == std::string::npos) {
            name = "region_" + std::to_string(r.id);
        }
        out << "REGION " << id << " " << name << "\n";
        int on_line = 0;
        for (const RegionSide& side : r.sides) {
            auto it = tface_of_patch.find(side.patch);
            if (it == tface_of_patch.end()) {
                continue;  // a patch without faces is not written
            }
            // Same convention as the reader: '-' = front (the side the normals point to).
            out << (on_line == 0 ? " " : "") << " " << (side.front ? '-' : '+') << it->second;
            if (++on_line == 5) {
                out << "\n";
                on_line = 0;
            }
        }
        out << (on_line == 0 ? " " : "") << " 0\n";
    }
    out << "END\n";
    for (std::size_t si = 0; si < model.surfaces.size(); ++si) {
        write_tsurf(model.surfaces[si], layouts[si], model.meta, out);
    }
    check_stream(out, "a GOCAD Model3d file");
}

}  // namespace geomesh

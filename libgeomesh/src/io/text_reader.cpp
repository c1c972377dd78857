#include "text_reader.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>

#include "geomesh/core/error.h"

namespace geomesh::detail {

bool LineReader::next(std::string& line) {
    // In chunks, so that a line is never longer than kMaxLineBytes in memory: a binary or
    // corrupt file without newlines is refused at the bound instead of read whole into a line.
    line.clear();
    char buf[1 << 16];
    bool any = false;
    for (;;) {
        in_.getline(buf, sizeof buf);
        const auto got = static_cast<std::size_t>(in_.gcount());
        if (in_.bad()) {
            throw IoError(source_ + ": read error after line " + std::to_string(line_));
        }
        if (in_.eof()) {  // the last line, without a newline (or nothing left)
            line.append(buf, got);
            any = any || got > 0;
            break;
        }
        if (!in_.fail()) {  // the newline was read (and counted in gcount)
            line.append(buf, got > 0 ? got - 1 : 0);
            any = true;
            break;
        }
        // The chunk filled up before a newline: the line goes on.
        line.append(buf, got);
        any = true;
        in_.clear();
        if (line.size() > kMaxLineBytes) {
            ++line_;
            fail("line longer than " + std::to_string(kMaxLineBytes >> 20) +
                 " MiB: not a text file of this format");
        }
    }
    if (!any) {
        return false;
    }
    ++line_;
    if (!line.empty() && line.back() == '\r') {
        line.pop_back();
    }
    if (line.find('\0') != std::string::npos) {
        fail("unexpected NUL byte: binary data in a text file");
    }
    return true;
}

void LineReader::fail(const std::string& message) const {
    throw IoError(source_ + ":" + std::to_string(line_) + ": " + message);
}

std::vector<std::string_view> split(std::string_view line, bool commas) {
    std::vector<std::string_view> out;
    split_into(line, out, commas);
    return out;
}

void split_into(std::string_view line, std::vector<std::string_view>& out, bool commas) {
    out.clear();
    std::size_t i = 0;
    auto is_sep = [&](char c) { return c == ' ' || c == '\t' || (commas && c == ','); };
    while (i < line.size()) {
        while (i < line.size() && is_sep(line[i])) {
            ++i;
        }
        std::size_t j = i;
        while (j < line.size() && !is_sep(line[j])) {
            ++j;
        }
        if (j > i) {
            out.push_back(line.substr(i, j - i));
        }
        i = j;
    }
}

std::string_view trim(std::string_view s) {
    std::size_t b = 0, e = s.size();
    while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) {
        ++b;
    }
    while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) {
        --e;
    }
    return s.substr(b, e - b);
}

bool starts_with_ci(std::string_view s, std::string_view prefix) {
    if (s.size() < prefix.size()) {
        return false;
    }
    for (std::size_t i = 0; i < prefix.size(); ++i) {
        if (std::toupper(static_cast<unsigned char>(s[i])) !=
            std::toupper(static_cast<unsigned char>(prefix[i]))) {
            return false;
        }
    }
    return true;
}

std::string to_upper(std::string_view s) {
    std::string out(s);
    for (char& c : out) {
        c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    }
    return out;
}

double parse_double(std::string_view token, const LineReader& r, const char* what) {
    double v = 0.0;
    const char* b = token.data();
    const char* e = b + token.size();
    if (b != e && *b == '+') {
        ++b;
    }
    auto [p, ec] = std::from_chars(b, e, v);
    // Fortran-style exponents (1.0D+03) appear in some Abaqus and GOCAD exports.
    if (ec == std::errc() && p != e && (*p == 'D' || *p == 'd')) {
        std::string t(b, e);
        t[static_cast<std::size_t>(p - b)] = 'e';
        return parse_double(t, r, what);
    }
    if (ec == std::errc::result_out_of_range) {
        r.fail(std::string(what) + " out of range: '" + std::string(token) + "'");
    }
    if (ec != std::errc() || p != e) {
        r.fail(std::string("expected a number for ") + what + ", found '" + std::string(token) +
               "'");
    }
    if (!std::isfinite(v)) {
        r.fail(std::string(what) + " is not finite: '" + std::string(token) + "'");
    }
    return v;
}

long long parse_int(
    std::string_view token, const LineReader& r, const char* what, long long lo, long long hi) {
    long long v = 0;
    const char* b = token.data();
    const char* e = b + token.size();
    if (b != e && *b == '+') {
        ++b;
    }
    auto [p, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || p != e) {
        r.fail(std::string("expected an integer for ") + what + ", found '" + std::string(token) +
               "'");
    }
    if (v < lo || v > hi) {
        r.fail(std::string(what) + " " + std::to_string(v) + " out of range [" +
               std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return v;
}

}  // namespace geomesh::detail

#pragma once
// Line-oriented parsing helpers shared by the text readers. Every failure throws IoError with
// "<source>:<line>: <message>". Nothing here sizes an allocation from an untrusted count.

#include <algorithm>
#include <cstddef>
#include <istream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace geomesh::detail {

/// Longest line a text reader accepts (ASCII cube rows of a 10^6-cell section stay far below).
inline constexpr std::size_t kMaxLineBytes = std::size_t(64) << 20;

/// Reads lines (any of \n, \r\n), strips trailing CR and counts them; a line longer than
/// kMaxLineBytes is refused.
class LineReader {
public:
    LineReader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {}

    /// Next line into `line`; false at end of input. Throws on a read error or a NUL byte in a
    /// text line (a binary file given to a text reader).
    bool next(std::string& line);
    std::size_t line_no() const { return line_; }
    const std::string& source() const { return source_; }
    [[noreturn]] void fail(const std::string& message) const;

private:
    std::istream& in_;
    std::string source_;
    std::size_t line_ = 0;
};

/// Splits on spaces, tabs (and optionally commas) into views of `line`.
std::vector<std::string_view> split(std::string_view line, bool commas = false);
/// The same into `out` (cleared first), so that a reader's loop reuses one vector.
void split_into(std::string_view line, std::vector<std::string_view>& out, bool commas = false);

/// Ids of a file (node and element numbers) to values: a plain array while the ids stay dense
/// (the usual 1..N), a hash map for the ids far beyond their count, so that a million lookups
/// cost array reads and an id of 10^15 costs no memory.
template <class V>
class IdIndex {
public:
    /// False (and nothing changed) when `id` is already there.
    bool insert(long long id, const V& value) {
        if (find(id)) return false;
        ++count_;
        if (id >= 0 && static_cast<std::size_t>(id) < std::max<std::size_t>(1u << 16, 4 * count_)) {
            const auto i = static_cast<std::size_t>(id);
            if (i >= has_.size()) {
                has_.resize(std::max(i + 1, 2 * has_.size()), 0);
                dense_.resize(has_.size());
            }
            has_[i] = 1;
            dense_[i] = value;
        } else {
            sparse_.emplace(id, value);
        }
        return true;
    }
    const V* find(long long id) const {
        if (id >= 0 && static_cast<std::size_t>(id) < has_.size()) {
            if (has_[static_cast<std::size_t>(id)]) return &dense_[static_cast<std::size_t>(id)];
        }
        if (sparse_.empty()) return nullptr;
        const auto it = sparse_.find(id);
        return it == sparse_.end() ? nullptr : &it->second;
    }
    std::size_t size() const { return count_; }

private:
    std::vector<V> dense_;
    std::vector<char> has_;
    std::unordered_map<long long, V> sparse_;
    std::size_t count_ = 0;
};
std::string_view trim(std::string_view s);
bool starts_with_ci(std::string_view s, std::string_view prefix);
std::string to_upper(std::string_view s);

/// Parses a finite double; fails naming `what`.
double parse_double(std::string_view token, const LineReader& r, const char* what);
/// Parses an integer in [lo, hi]; fails naming `what`.
long long parse_int(std::string_view token,
                    const LineReader& r,
                    const char* what,
                    long long lo = -(1LL << 62),
                    long long hi = (1LL << 62));

/// A count read from a header, capped for reservation: returns min(n, cap).
inline std::size_t reserve_hint(long long n, std::size_t cap = 1u << 20) {
    return n <= 0 ? 0 : (static_cast<std::size_t>(n) < cap ? static_cast<std::size_t>(n) : cap);
}

}  // namespace geomesh::detail

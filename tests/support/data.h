#pragma once
// Where the real data of ../shared/data is, for tests that read it in place.

#include <cstdlib>
#include <filesystem>
#include <string>

namespace geomesh::test {

/// ../shared/data next to the checkout (or $GEOMESH_SHARED_DATA).
inline std::filesystem::path shared_data() {
    if (const char* env = std::getenv("GEOMESH_SHARED_DATA")) {
        return env;
    }
    return std::filesystem::path(GEOMESH_SOURCE_DIR) / ".." / "shared" / "data";
}

inline bool has_shared_data(const std::string& sub) {
    return std::filesystem::exists(shared_data() / sub);
}

}  // namespace geomesh::test

#define GM_REQUIRE_DATA(sub)                                                                \
    do {                                                                                    \
        if (!::geomesh::test::has_shared_data(sub)) {                                       \
            GTEST_SKIP() << "shared data '" << (sub) << "' not found under "                \
                         << ::geomesh::test::shared_data() << " (set GEOMESH_SHARED_DATA)"; \
        }                                                                                   \
    } while (false)

#include "geomesh/core/error.h"

namespace geomesh::detail {

void assertion_failed(const char* expr, const char* file, int line, const std::string& msg) {
    std::string text =
        std::string("internal error: ") + expr + " failed at " + file + ":" + std::to_string(line);
    if (!msg.empty()) {
        text += " (" + msg + ")";
    }
    throw InvariantViolation(text);
}

}  // namespace geomesh::detail

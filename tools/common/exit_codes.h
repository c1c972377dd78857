#pragma once
// Exit codes of every gm-* tool (STYLE.md sec. 5).

namespace geomesh::tools {

enum ExitCode : int {
    kExitOk = 0,
    kExitInternal = 1,   ///< internal error (a bug)
    kExitUsage = 2,      ///< usage, config or parameter error
    kExitInput = 3,      ///< input unreadable or invalid
    kExitAlgorithm = 4,  ///< algorithm failure, nothing written
    kExitWarnings = 5,   ///< --strict only: output written but warnings raised
};

}  // namespace geomesh::tools

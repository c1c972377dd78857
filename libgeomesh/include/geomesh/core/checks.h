#pragma once
/// \file checks.h
/// Model invariants (DESIGN.md): every face has its surface's id and a known patch; linked nodes
/// coincide exactly; every shared edge exists with the same nodes on every surface that holds it;
/// the link index agrees with the `v:node` properties. Tests call expect_valid() after every
/// algorithm; stages may call check_model() under GM_EXPENSIVE_CHECK.

#include <string>
#include <vector>

#include "geomesh/core/model.h"

namespace geomesh {

/// Every violated invariant, as a message naming the entity (empty when the model is valid).
std::vector<std::string> model_violations(const Model& model, std::size_t max_messages = 20);

/// \throws InvariantViolation listing the first violations.
void check_model(const Model& model);

}  // namespace geomesh

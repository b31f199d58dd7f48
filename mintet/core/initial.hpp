// The placing (beneath-beyond) triangulation: random and ordered peeling's
// initial chromosomes, the same tets as mintet.reference.placing.beneath_beyond.
#pragma once

#include <vector>

#include "problem.hpp"
#include "tetra.hpp"

namespace mintet {

// Insert the points in `order` (a permutation of 0..n-1), coning each to the
// hull facets it sees strictly.  Throws std::invalid_argument naming a point
// that sees none (not a vertex of the hull of the points before it).
std::vector<Tet> placing(const Problem& P, const std::vector<int>& order);

}  // namespace mintet

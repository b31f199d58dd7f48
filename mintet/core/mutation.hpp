// Mutation: one flip of a chromosome, chosen at random or by degree ranking.
// The oracle is mintet/reference/flips.py's mutate (the same draws, in the same order).
#pragma once

#include <cstddef>

#include "rng.hpp"
#include "tetra.hpp"

namespace mintet {

// On degenerate problems, the share of mutations spent on count-neutral 2-2 / 4-4
// flips when any is legal (exported to Python as P_NEUTRAL).
constexpr double kPNeutral = 0.3;

// One flip: 3-2 with probability p32, else 2-3 (the other kind if the chosen has
// none), a share kPNeutral of 2-2 / 4-4 on degenerate problems; random or
// degree-ranked choice.  Returns the kind made (kNone: no legal flip).
FlipKind mutate(Tetra& t, Rng& rng, double p32, bool ranking);

// The degree-ranked candidate of a kind (23: max deg(d)+deg(e) of the new edge;
// 32: min of the removed edge; ties uniformly by code order).  Index into the set.
size_t choose_ranked(const Tetra& t, int kind, Rng& rng);

}  // namespace mintet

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

// A chosen flip of one chromosome, to be made on it (or on a copy of it) later.
struct Flip {
  FlipKind kind = kNone;  // kNone: no legal flip; otherwise it names the member that is set
  // One candidate's storage (a deferred child keeps a Flip: 40 bytes, not 104, to zero and move).
  union {
    Cand23 c23{};
    Cand32 c32;
    CandN cn;
  };
};

// One flip: 3-2 with probability p32, else 2-3 (the other kind if the chosen has
// none), a share kPNeutral of 2-2 / 4-4 on degenerate problems; random or
// degree-ranked choice.  Returns the kind made (kNone: no legal flip).
FlipKind mutate(Tetra& t, Rng& rng, double p32, bool ranking);

// mutate in two halves, with the same draws: the choice reads t only, so a GA can
// defer making a child until someone needs it (most children of a generation are
// never chosen as parents).
Flip choose_flip(const Tetra& t, Rng& rng, double p32, bool ranking);
void make_flip(Tetra& t, const Flip& f);
// What a 2-3 or 3-2 flip does to the chromosome: its internal edges (+1 / -1) and
// the fingerprint after it (zkey).
int64_t edge_change(const Flip& f);
uint64_t zkey_after(const Tetra& t, const Flip& f);

// The degree-ranked candidate of a kind (23: max deg(d)+deg(e) of the new edge;
// 32: min of the removed edge; ties uniformly by code order).  Index into the set.
size_t choose_ranked(const Tetra& t, int kind, Rng& rng);

}  // namespace mintet

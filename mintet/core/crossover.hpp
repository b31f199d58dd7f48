// SUB crossover (the paper's common sub-boundary) by face closure; the oracle is
// mintet/reference/crossover.py (the same regions, and the same children from the same draws).
#pragma once

#include <memory>
#include <vector>

#include "rng.hpp"
#include "tetra.hpp"

namespace mintet {

struct Region {
  std::vector<Tet> c1, c2;  // tets of T1 \ T2 and of T2 \ T1
  bool too_large = false;
};

// The smallest regions C1 of T1 \ T2 (holding `seeds`) and C2 of T2 \ T1 with one
// oriented boundary, by the three forced moves of mintet.reference.crossover.component.
// Stops with too_large once they hold more than `limit` tets (limit < 0: none).
Region component(const Tetra& t1, const Tetra& t2, const std::vector<Tet>& seeds, int limit);

struct Crossed {
  std::shared_ptr<Tetra> child1, child2;  // null when not effective: the children are the parents
  bool effective;
};

// Makes copies of chromosomes; a population passes one that reuses retired members.
using Cloner = std::shared_ptr<Tetra> (*)(const Tetra& t, void* ctx);
std::shared_ptr<Tetra> plain_clone(const Tetra& t, void* ctx);

// Picks a random internal edge of T1 absent from T2 (or of T2 absent from T1),
// grows its component and swaps it; not effective (no children made: they are the
// parents) when there is no such edge, the component is the whole difference, or it
// exceeds `limit`.
Crossed crossover(const std::shared_ptr<const Tetra>& t1, const std::shared_ptr<const Tetra>& t2, Rng& rng, int limit,
                  Cloner clone = plain_clone, void* ctx = nullptr);

constexpr int kRegionLimit = 400;  // exported as REGION_LIMIT (tested equal to the reference's)

}  // namespace mintet

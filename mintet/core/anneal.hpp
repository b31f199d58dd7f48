// Simulated annealing on the internal-edge count, as a rejection-free chain: each
// step makes one flip, a 3-2 with weight 1 and a 2-3 or a count-neutral 2-2 / 4-4
// with weight exp(-1 / temperature); the temperature falls geometrically from
// t_hot to t_cold over `steps`.  The memetic algorithm improves its children so.
// Neutral flips weigh what a 2-3 weighs, not 1: a polygonal facet has dozens of
// them at every state, and at weight 1 a cold chain spends nearly every step
// re-triangulating its facets without testing the result by a 2-3 / 3-2 move
// (on prisms over 20- to 40-gons the search then ended one or two tetrahedra
// above the optimum; see results/degenerate-anneal/).
#pragma once

#include <cstdint>

#include "crossover.hpp"
#include "population.hpp"

namespace mintet {

// The temperatures of the memetic algorithm's anneals (MemeticParams starts from them too).
constexpr double kTHot = 0.6;
constexpr double kTCold = 0.08;

struct AnnealParams {
  int64_t steps = 0;
  double t_hot = kTHot, t_cold = kTCold;
  int64_t target = 0;  // stop once the chain holds at most this many internal edges; < 0: never
  // Stop at this wall-clock time (seconds since the epoch, as Python's time.time(), so that one
  // value means the same on every node); <= 0: never.  A time budget then bounds every anneal.
  double deadline = 0;
};

// Wall-clock seconds since the epoch (time.time()).
double wall_seconds();

struct AnnealResult {
  TetraPtr best;
  int64_t best_at = 0;  // step at which the best was first held
  int64_t steps = 0;
  int64_t flips_23 = 0, flips_32 = 0;
};

class Anneal {
 public:
  explicit Anneal(const AnnealParams& p);

  // One chain from `cur`, which is walked in place; the best state seen is
  // returned (possibly `cur` itself).  Copies are made by `clone`.
  AnnealResult walk(TetraPtr cur, Rng& rng, Cloner clone = plain_clone, void* ctx = nullptr) const;
  // Anneal a copy of every member once, in order, from the population's generator:
  // a population of local optima.  Returns the row of the population after it.
  GenStats evolve(Population& pop) const;

  AnnealParams params;
};

}  // namespace mintet

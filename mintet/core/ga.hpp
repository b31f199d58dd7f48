// The genetic algorithm of Chen, Hsieh and Wang on a Population.
//
// One generation: the `elitism` best members (ties by index) pass unchanged; the
// rest of the new population is filled by pairs of parents drawn by roulette
// wheel (weight worst - e + 1), crossed (SUB crossover) with probability
// `crossover_rate` and otherwise copied, and each child is mutated (one flip)
// with probability `mutation_rate`.
#pragma once

#include <cstdint>
#include <vector>

#include "crossover.hpp"
#include "population.hpp"

namespace mintet {

struct GAParams {
  int64_t generations = -1;  // the budget of a population's generation counter; < 0: 20 n
  int64_t population = -1;   // the size of an initial population; < 0: 40 for n <= 15, else 50
  int64_t elitism = 1;
  double crossover_rate = 0.05;
  double mutation_rate = 0.7;
  double flip_rate = 0.5;  // probability that a mutation tries a 3-2 flip
  bool ranking = false;    // degree-ranked instead of random mutation
  int64_t region_limit = kRegionLimit;
  int64_t target = 0;  // stop once the best has at most this many internal edges; < 0: never

  // A copy with the size-dependent defaults (the paper's) filled in for n points.
  GAParams for_n(int n) const;
};

class GA {
 public:
  explicit GA(const GAParams& p = GAParams());

  GenStats step(Population& pop) const;  // one generation
  // Up to `generations` generations (< 0: until the budget), stopping early at the target
  // or when `observe` asks to; returns their rows.
  std::vector<GenStats> evolve(Population& pop, int64_t generations = -1, const Observer& observe = {}) const;
  bool done(const Population& pop) const { return params.target >= 0 && pop.best_ever->internal_edges() <= params.target; }

  GAParams params;
};

}  // namespace mintet

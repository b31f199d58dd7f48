// The memetic algorithm: a small population of annealed local optima, recombined.
//
// One generation: two parents by binary tournament; with probability
// crossover_rate their SUB crossover, else a copy of one; every child improved by
// an anneal (anneal.hpp); a child replaces the worst member other than the best if
// it is no worse and not already present (distinct chromosomes keep the population
// diverse).  After `restart` generations without a new best, every member but the
// best restarts from a hot anneal of the best.  `initialize` anneals the initial
// population once, before the first generation.
#pragma once

#include <cstdint>
#include <vector>

#include "anneal.hpp"
#include "crossover.hpp"
#include "population.hpp"

namespace mintet {

// The size-dependent defaults' limits.  A rejection-free anneal needs steps in
// proportion to n to improve a chromosome at all (at n = 10,000, 300 n steps
// reach far lower counts than three times as many anneals of 100 n), and at
// large n the generations after the initial anneals rarely find a better one:
// so kImproveMax bounds one anneal only beyond n = 10,000, and kGenerationSteps
// bounds a population's generations instead.
constexpr int64_t kImproveMax = 3000000;
constexpr int64_t kGenerationSteps = 9000000;
constexpr int64_t kMinGenerations = 2;
constexpr int64_t kGenerations = 200;

struct MemeticParams {
  int64_t population = 4;
  // Budget per population (patience usually ends a run long before); < 0: 200 up to
  // n = 1000, above that as many as kGenerationSteps annealing steps allow (at least 2).
  int64_t generations = -1;
  // Annealing steps per child; < 0: min(300 n, max(1000, 4 n^2), kImproveMax).
  int64_t improve = -1;
  double t_hot = kTHot, t_cold = kTCold;
  double crossover_rate = 0.5;  // SUB crossover of two tournament winners, else a copy of one
  int64_t restart = 6;          // generations without a new best before the others restart (0: never)
  double restart_hot = 1.5;     // their anneal starts this hot, from the best
  int64_t patience = 12;        // converged after this many generations without a new best
  int64_t region_limit = kRegionLimit;
  int64_t target = 0;  // stop once the best has at most this many internal edges; < 0: never
  double deadline = 0;  // stop at this wall-clock time, inside an anneal too (AnnealParams); <= 0: never

  // A copy with the size-dependent default (improve) filled in for n points.
  MemeticParams for_n(int n) const;
};

class Memetic {
 public:
  explicit Memetic(const MemeticParams& p = MemeticParams());

  void initialize(Population& pop) const;  // anneal every member once
  GenStats step(Population& pop) const;    // one generation
  // Up to `generations` generations (< 0: until the budget), stopping early at the
  // target, on convergence or when `observe` asks to; returns their rows.
  std::vector<GenStats> evolve(Population& pop, int64_t generations = -1, const Observer& observe = {}) const;
  bool done(const Population& pop) const { return params.target >= 0 && pop.best_ever->internal_edges() <= params.target; }
  bool converged(const Population& pop) const { return pop.idle >= params.patience; }
  bool late() const { return params.deadline > 0 && wall_seconds() >= params.deadline; }

  MemeticParams params;
};

}  // namespace mintet

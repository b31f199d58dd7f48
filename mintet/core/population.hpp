// A population of chromosomes: members, their fitness (internal edges), the random
// generator the algorithms draw from, the best ever held, and the generation counters.
// Algorithms (ga.hpp, memetic.hpp, anneal.hpp, localsearch.hpp) evolve it; migration
// policies (mintet.islands.migration) change it through set_member and note_best.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "rng.hpp"
#include "tetra.hpp"

namespace mintet {

using TetraPtr = std::shared_ptr<Tetra>;

// One row of a run's history: a population's state after a generation (or block
// of flips), and what that generation did.
struct GenStats {
  int64_t generation, best, worst;
  double mean;
  int64_t distinct, flips_23, flips_32, crossovers, crossover_attempts;
};

// Sees every row an algorithm's evolve produces; returning true stops the run.
using Observer = std::function<bool(const GenStats&)>;

class Population {
 public:
  // Members are never changed after they enter (a mutated child is a fresh copy),
  // so one chromosome may sit in several places and in several populations.
  Population(std::vector<TetraPtr> members, Rng rng);

  int n() const { return members.front()->n(); }
  size_t size() const { return members.size(); }
  // The state now, with the given counts of what the last generation did.
  GenStats stats(int64_t f23 = 0, int64_t f32 = 0, int64_t cx = 0, int64_t att = 0) const;
  std::vector<size_t> ranking() const;  // best to worst, ties by index
  size_t best_index() const;            // the first member of least fitness
  void set_member(size_t i, TetraPtr t);  // best_ever is updated by note_best, after a batch
  void note_best();  // best_ever <- the best member if strictly better (at this generation)
  // Replace every member (a generation); retired members nobody else holds are recycled.
  void replace_all(std::vector<TetraPtr> next);

  // A copy of t in a retired member's storage when one is free (no allocation).
  TetraPtr clone(const Tetra& t);
  static TetraPtr clone_into(const Tetra& t, void* self) { return static_cast<Population*>(self)->clone(t); }

  std::vector<TetraPtr> members;
  std::vector<int64_t> fit;
  Rng rng;
  int64_t generation = 0;
  TetraPtr best_ever;
  int64_t best_generation = 0;
  int64_t migrants_in = 0;
  int64_t stale = 0;     // generations without a new best since the last one or the last restart (memetic)
  int64_t idle = 0;      // generations since the last one that found a new best (memetic patience)
  int64_t restarts = 0;  // memetic restarts

 private:
  std::vector<TetraPtr> spare_;  // retired members nobody else holds
};

// The loop every algorithm's evolve shares: up to `count` generations (< 0: no
// limit) while go() holds, each one's row to `observe` (true: stop) and returned.
template <class Go, class Step>
std::vector<GenStats> run_generations(int64_t count, Go go, Step step, const Observer& observe) {
  std::vector<GenStats> rows;
  for (int64_t i = 0; (count < 0 || i < count) && go(); ++i) {
    rows.push_back(step());
    if (observe && observe(rows.back())) break;
  }
  return rows;
}

}  // namespace mintet

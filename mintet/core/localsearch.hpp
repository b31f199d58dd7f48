// Descent with tabu kicks, the GA's honest peer: random 3-2 flips while any is
// legal; when stuck, `kick` random 2-3 flips whose new edges are tabu for the next
// descent; every `restart` kicks without improvement back to the best seen.
#pragma once

#include <cstdint>
#include <vector>

#include "population.hpp"

namespace mintet {

struct LocalSearchParams {
  int64_t flips = 0;    // the budget
  int64_t kick = 2;     // 2-3 flips per kick
  int64_t restart = 20; // kicks without improvement before returning to the best
  int64_t block = 35;   // flips per history row
  int64_t target = 0;   // stop once the best has at most this many internal edges; < 0: never
};

class LocalSearch {
 public:
  explicit LocalSearch(const LocalSearchParams& p = LocalSearchParams());

  // Walks from member 0 of `pop` (a copy) for the flip budget; one row per `block`
  // flips (best, current), the last one for the flips left over.  Afterwards member
  // 0 is the best seen, pop.generation the last row's number and pop.best_generation
  // the row in which the best was first reached.
  std::vector<GenStats> evolve(Population& pop, const Observer& observe = {}) const;

  LocalSearchParams params;
};

}  // namespace mintet

// Mutation, the paper's GA population, and the local-search descent, on Tetra.
// The semantics are those of mintet/flips.py (mutate), mintet/ga.py (Population)
// and mintet/localsearch.py; the random streams are the compiled engine's own.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "crossover.hpp"
#include "rng.hpp"
#include "tetra.hpp"

namespace mintet {

// On degenerate problems, the share of mutations spent on count-neutral 2-2 / 4-4
// flips when any is legal (mintet.flips.P_NEUTRAL).
constexpr double kPNeutral = 0.3;

// One flip: 3-2 with probability p32, else 2-3 (the other kind if the chosen has
// none), a share kPNeutral of 2-2 / 4-4 on degenerate problems; random or
// degree-ranked choice.  Returns the kind made (kNone: no legal flip).
FlipKind mutate(Tetra& t, Rng& rng, double p32, bool ranking);

// The degree-ranked candidate of a kind (23: max deg(d)+deg(e) of the new edge;
// 32: min of the removed edge; ties uniformly by code order).  Index into the set.
size_t choose_ranked(const Tetra& t, int kind, Rng& rng);

struct GAParams {
  int elitism = 1;
  double crossover_rate = 0.05;
  double mutation_rate = 0.7;
  double flip_rate = 0.5;
  bool ranking = false;
  int region_limit = kRegionLimit;
  int64_t target = 0;  // stop once the best has at most this many internal edges; < 0: never
};

struct GenStats {
  int64_t generation, best, worst;
  double mean;
  int64_t distinct, flips_23, flips_32, crossovers, crossover_attempts;
};

using TetraPtr = std::shared_ptr<Tetra>;

// A GA population.  Members are never changed after they enter it (a mutated
// child is a fresh copy), so unchanged children share their parent's object.
class Population {
 public:
  Population(std::vector<TetraPtr> members, const GAParams& params, Rng rng);

  GenStats step();
  GenStats stats(int64_t f23 = 0, int64_t f32 = 0, int64_t cx = 0, int64_t att = 0) const;
  std::vector<size_t> ranking() const;  // best to worst, ties by index
  std::vector<TetraPtr> emigrants(int m) const;
  // Fair replacement: each migrant (best first) replaces the current worst
  // non-elite member if strictly better; returns how many entered.
  int immigrate(const std::vector<TetraPtr>& migrants);
  bool done() const { return params.target >= 0 && best_ever->internal_edges() <= params.target; }
  void set_member(size_t i, TetraPtr t);

  // A copy of t in a retired member's storage when one is free (no allocation).
  TetraPtr clone(const Tetra& t);

  std::vector<TetraPtr> members;
  std::vector<int64_t> fit;
  GAParams params;
  Rng rng;
  int64_t generation = 0;
  TetraPtr best_ever;
  int64_t best_generation = 0;
  int64_t migrants_in = 0;
  int64_t stale = 0;     // memetic generations since the last new best
  int64_t restarts = 0;

  void note_best_public() { note_best(); }

 private:
  void note_best();
  std::vector<TetraPtr> spare_;  // retired members nobody else holds
};

struct SearchRow {
  int64_t generation, best, current, flips_23, flips_32;
};

struct LocalSearchResult {
  TetraPtr best;
  int64_t best_at = 0;  // flips done when the best was reached
  int64_t flips = 0;
  std::vector<SearchRow> history;
};

// Descent with tabu kicks (mintet.localsearch): random 3-2 flips while any is
// legal; when stuck, `kick` random 2-3 flips whose new edges are tabu for the
// next descent; every `restart` kicks without improvement back to the best.
LocalSearchResult local_search(const Tetra& start, Rng& rng, int64_t flips, int kick, int restart, int block,
                               int64_t target);

struct AnnealResult {
  TetraPtr best;
  int64_t best_at = 0;  // step at which the best was first held
  int64_t steps = 0;
  int64_t flips_23 = 0, flips_32 = 0;
};

// Simulated annealing on the internal-edge count, as a rejection-free chain:
// each step makes one flip, a 3-2 (or count-neutral 2-2 / 4-4) with weight 1
// and a 2-3 with weight exp(-1 / temperature); the temperature falls
// geometrically from t0 to t1 over `steps`.  Stops early at `target` (< 0: never).
// `cur` is walked in place; the best state seen is returned (possibly `cur`).
AnnealResult anneal(TetraPtr cur, Rng& rng, int64_t steps, double t0, double t1, int64_t target,
                    Cloner clone = plain_clone, void* ctx = nullptr);

// The memetic algorithm's settings (see memetic_step).
struct MemeticParams {
  int64_t improve = 20000;      // annealing steps per offspring
  double t_hot = 0.6, t_cold = 0.08;
  double crossover_rate = 0.5;  // SUB crossover of two tournament winners, else a copy of one
  int restart = 0;              // generations without a new best before the others restart (0: never)
  double restart_hot = 1.5;     // their annealing starts this hot, from the best
};

// One memetic generation on `pop`: two binary-tournament parents, SUB crossover
// (or a copy), every child improved by annealing, each child replacing the worst
// non-best member if it is no worse and not already present (distinct
// chromosomes keep the population diverse); after `restart` generations without
// a new best, every member but the best restarts from a hot anneal of the best.
GenStats memetic_step(Population& pop, const MemeticParams& mp);

}  // namespace mintet

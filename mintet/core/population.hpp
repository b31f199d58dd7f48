// A population of chromosomes: members, their fitness (internal edges), the random
// generator the algorithms draw from, the best ever held, and the generation counters.
// Algorithms (ga.hpp, memetic.hpp, anneal.hpp, localsearch.hpp) evolve it; migration
// policies (mintet.islands.migration) change it through set_member and note_best.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "mutation.hpp"
#include "rng.hpp"
#include "tetra.hpp"

namespace mintet {

using TetraPtr = std::shared_ptr<Tetra>;

// A member not made yet: a parent and the flip that makes it from the parent.
struct Deferred {
  TetraPtr base;  // null: nothing deferred
  Flip flip;
};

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

  int n() const { return best_ever->n(); }
  size_t size() const { return members_.size(); }
  // Member i, made now if it was deferred (see defer).
  const TetraPtr& member(size_t i) const;
  const std::vector<TetraPtr>& members() const;  // every member made
  bool holds(uint64_t zkey) const;  // some member (made or deferred) has this fingerprint
  // The state now, with the given counts of what the last generation did.
  GenStats stats(int64_t f23 = 0, int64_t f32 = 0, int64_t cx = 0, int64_t att = 0) const;
  // The k best member indices (all: k >= size), best to worst, ties by index.
  std::vector<size_t> ranking(size_t k = SIZE_MAX) const;
  size_t best_index() const;            // the first member of least fitness
  void set_member(size_t i, TetraPtr t);  // best_ever is updated by note_best, after a batch
  void note_best();  // best_ever <- the best member if strictly better (at this generation)

  // The next generation, gathered by an algorithm and put in place by replace_all: made
  // members, and deferred ones (a parent and the 2-3 or 3-2 flip that makes the child).
  // A GA child is made only when it is chosen as a parent, kept as the best or asked
  // for; about a third are never chosen, and a child whose parent nobody else holds is
  // made in the parent's storage instead of a copy.
  struct Next {
    std::vector<TetraPtr> members;
    std::vector<Deferred> deferred;  // parallel: base null where the member is made
    std::vector<int64_t> fit;
    std::vector<uint64_t> zkey;
    void add(TetraPtr t);
    void defer(TetraPtr parent, const Flip& f);  // f: k23 or k32
    size_t size() const { return members.size(); }
    void reserve(size_t k);
  };
  // Replace every member (a generation); retired members nobody else holds are recycled.
  void replace_all(Next next);

  // A copy of t in a retired member's storage when one is free (no allocation).
  TetraPtr clone(const Tetra& t) const;
  static TetraPtr clone_into(const Tetra& t, void* self) { return static_cast<Population*>(self)->clone(t); }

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
  void retire(TetraPtr& t) const;
  double mean_fitness() const;
  int64_t distinct() const;  // how many different fingerprints the members have
  // Making a deferred member changes storage, not the population's value: the
  // accessors stay const.
  mutable std::vector<TetraPtr> members_;
  mutable std::vector<Deferred> deferred_;  // parallel to members_
  std::vector<uint64_t> zkey_;              // each member's fingerprint, deferred ones too
  mutable std::vector<TetraPtr> spare_;     // retired members nobody else holds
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

#include "ga.hpp"

#include <algorithm>
#include <stdexcept>

#include "mutation.hpp"
#include "population.hpp"

namespace mintet {

GAParams GAParams::for_n(int n) const {
  GAParams p = *this;
  if (p.generations < 0) p.generations = 20 * int64_t(n);
  if (p.population < 0) p.population = n <= 15 ? 40 : 50;
  return p;
}

GA::GA(const GAParams& p) : params(p) {
  if (p.elitism < 0) throw std::invalid_argument("elitism must be >= 0");
  for (double r : {p.crossover_rate, p.mutation_rate, p.flip_rate})
    if (!(r >= 0.0 && r <= 1.0)) throw std::invalid_argument("rates must be in [0, 1]");
}

GenStats GA::step(Population& pop) const {
  const size_t size = pop.size();
  const std::vector<size_t> order = pop.ranking(size_t(params.elitism));
  Population::Next next;
  next.reserve(size);
  for (size_t i : order) next.add(pop.member(i));
  // Roulette wheel: weight worst - e + 1, so the worst keeps weight 1.
  const std::vector<int64_t>& fit = pop.fit;
  const int64_t worst = *std::max_element(fit.begin(), fit.end());
  std::vector<double> cum(size);
  double total = 0;
  for (size_t i = 0; i < size; ++i) {
    total += double(worst - fit[i] + 1);
    cum[i] = total;
  }
  Rng& rng = pop.rng;
  auto pick = [&]() {
    const double u = rng.random() * total;
    // std::upper_bound without branches (a pick is a coin the predictor cannot learn):
    // the first i with cum[i] > u lies in [lo, lo + len] throughout.
    size_t lo = 0;
    for (size_t len = size; len > 1; len -= len / 2) lo = cum[lo + len / 2] <= u ? lo + len / 2 : lo;
    return std::min(lo + (cum[lo] <= u), size - 1);
  };
  int64_t n23 = 0, n32 = 0, attempts = 0, effective = 0;
  while (next.size() < size) {
    TetraPtr p1 = pop.member(pick());
    TetraPtr p2 = pop.member(pick());
    TetraPtr kids[2];
    bool fresh;
    if (rng.random() < params.crossover_rate) {
      ++attempts;
      Crossed x = crossover(p1, p2, rng, int(params.region_limit), Population::clone_into, &pop);
      effective += x.effective;
      fresh = x.effective;
      kids[0] = fresh ? std::move(x.child1) : std::move(p1);
      kids[1] = fresh ? std::move(x.child2) : std::move(p2);
    } else {
      kids[0] = std::move(p1);
      kids[1] = std::move(p2);
      fresh = false;
    }
    for (int k = 0; k < 2 && next.size() < size; ++k) {
      TetraPtr t = std::move(kids[k]);
      if (rng.random() < params.mutation_rate) {
        const Flip f = choose_flip(*t, rng, params.flip_rate, params.ranking);
        n23 += f.kind == k23;
        n32 += f.kind == k32;
        if (f.kind == k23 || f.kind == k32) {
          next.defer(std::move(t), f);
          continue;
        }
        if (f.kind != kNone) {  // the rare neutral flips of degenerate problems are made at once
          if (!fresh) t = pop.clone(*t);
          make_flip(*t, f);
        }
      }
      next.add(std::move(t));
    }
  }
  pop.replace_all(std::move(next));
  ++pop.generation;
  pop.note_best();
  return pop.stats(n23, n32, effective, attempts);
}

std::vector<GenStats> GA::evolve(Population& pop, int64_t generations, const Observer& observe) const {
  const int64_t budget = params.for_n(pop.n()).generations;
  return run_generations(
      generations, [&] { return !done(pop) && pop.generation < budget; }, [&] { return step(pop); }, observe);
}

}  // namespace mintet

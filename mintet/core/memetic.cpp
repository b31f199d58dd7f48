#include "memetic.hpp"

#include <algorithm>
#include <stdexcept>

namespace mintet {

MemeticParams MemeticParams::for_n(int n) const {
  MemeticParams p = *this;
  // Steps per child, measured: 100 n reached the proven optimum on 40/40 sets of
  // n <= 30 and 10/10 of n = 50, but on 8/10 of n = 80, where 300 n reached 10/10.
  // 4 n^2 joins the two: small sets stay cheap, larger ones get 300 n, up to
  // kImproveMax (n = 10,000), beyond which one anneal would cost tens of seconds.
  const int64_t m = n;
  if (p.improve < 0) p.improve = std::min({300 * m, std::max(int64_t(1000), 4 * m * m), kImproveMax});
  // Up to n = 1000 the plain budget (patience ends runs first); above it a
  // population anneals about kGenerationSteps steps in its generations, so the
  // run's length stops growing with n once improve is capped.
  if (p.generations < 0)
    p.generations = m <= 1000 ? kGenerations : std::clamp(kGenerationSteps / std::max(p.improve, int64_t(1)), kMinGenerations, kGenerations);
  return p;
}

Memetic::Memetic(const MemeticParams& p) : params(p) {
  if (!(p.t_hot > 0) || !(p.t_cold > 0) || !(p.restart_hot > 0))
    throw std::invalid_argument("temperatures must be positive");
}

void Memetic::initialize(Population& pop) const {
  const MemeticParams p = params.for_n(pop.n());
  Anneal(AnnealParams{p.improve, p.t_hot, p.t_cold, p.target, p.deadline}).evolve(pop);
}

GenStats Memetic::step(Population& pop) const {
  const MemeticParams mp = params.for_n(pop.n());
  const Anneal improve(AnnealParams{mp.improve, mp.t_hot, mp.t_cold, mp.target, mp.deadline});
  const Anneal restart(AnnealParams{mp.improve, mp.restart_hot, mp.t_cold, mp.target, mp.deadline});
  const size_t size = pop.size();
  Rng& rng = pop.rng;
  auto tournament = [&]() {
    size_t i = size_t(rng.below(int64_t(size))), j = size_t(rng.below(int64_t(size)));
    return pop.fit[j] < pop.fit[i] ? j : i;
  };
  int64_t n23 = 0, n32 = 0, attempts = 0, effective = 0;
  const size_t a = tournament(), b = tournament();
  std::vector<TetraPtr> kids;
  if (size >= 2 && a != b && rng.random() < mp.crossover_rate) {
    ++attempts;
    Crossed x = crossover(pop.member(a), pop.member(b), rng, int(mp.region_limit), Population::clone_into, &pop);
    effective += x.effective;
    if (x.effective)
      kids = {x.child1, x.child2};
    else
      kids = {pop.clone(*pop.member(a)), pop.clone(*pop.member(b))};
  } else {
    kids = {pop.clone(*pop.member(a))};
  }
  const int64_t before = pop.best_ever->internal_edges();
  for (TetraPtr& kid : kids) {
    AnnealResult r = improve.walk(kid, rng, Population::clone_into, &pop);
    n23 += r.flips_23;
    n32 += r.flips_32;
    kid = r.best;
    // Replacement: distinct chromosomes only; the best member is never replaced.
    if (pop.holds(kid->zkey)) continue;
    const size_t keep = pop.best_index();
    int64_t worst = -1;
    size_t at = 0;
    for (size_t i = 0; i < size; ++i)
      if (i != keep && pop.fit[i] >= worst) {
        worst = pop.fit[i];
        at = i;
      }
    if (size == 1) {
      if (kid->internal_edges() <= pop.fit[0]) pop.set_member(0, kid);
    } else if (kid->internal_edges() <= worst) {
      pop.set_member(at, kid);
    }
  }
  ++pop.generation;
  pop.note_best();
  pop.stale = pop.best_ever->internal_edges() < before ? 0 : pop.stale + 1;
  // (Past the deadline a restart would only fill the population with unannealed copies of the best.)
  if (mp.restart > 0 && pop.stale >= mp.restart && size > 1 && !late()) {
    // Restart: every member but the best anneals again from the best, starting hot.
    const size_t keep = pop.best_index();
    for (size_t i = 0; i < size; ++i) {
      if (i == keep) continue;
      AnnealResult r = restart.walk(pop.clone(*pop.member(keep)), rng, Population::clone_into, &pop);
      n23 += r.flips_23;
      n32 += r.flips_32;
      pop.set_member(i, r.best);
    }
    pop.note_best();
    pop.stale = 0;
    ++pop.restarts;
  }
  // Patience counts across restarts: generations since the last that found a new best.
  pop.idle = pop.best_generation == pop.generation ? 0 : pop.idle + 1;
  return pop.stats(n23, n32, effective, attempts);
}

std::vector<GenStats> Memetic::evolve(Population& pop, int64_t generations, const Observer& observe) const {
  return run_generations(
      generations, [&, budget = params.for_n(pop.n()).generations] {
        return !done(pop) && pop.generation < budget && !converged(pop) && !late();
      },
      [&] { return step(pop); }, observe);
}

}  // namespace mintet

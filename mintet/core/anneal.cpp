#include "anneal.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

namespace mintet {

// A clock read every this many steps (~4 ms at a million steps a second).
constexpr int64_t kClockEvery = 4096;

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

Anneal::Anneal(const AnnealParams& p) : params(p) {
  if (!(p.t_hot > 0) || !(p.t_cold > 0)) throw std::invalid_argument("temperatures must be positive");
}

AnnealResult Anneal::walk(TetraPtr cur, Rng& rng, Cloner clone, void* ctx) const {
  const int64_t steps = params.steps, target = params.target;
  const double deadline = params.deadline;
  const double t0 = params.t_hot;
  AnnealResult res;
  TetraPtr best;  // the best state once the chain has left it (else cur is the best)
  int64_t best_e = cur->internal_edges();
  bool cur_is_best = true;  // the best is copied lazily, just before leaving it uphill
  const double ratio = steps > 0 ? std::log(params.t_cold / t0) / double(steps) : 0.0;
  int64_t s = 0;
  for (; s < steps; ++s) {
    if (target >= 0 && best_e <= target) break;
    if (deadline > 0 && s % kClockEvery == 0 && wall_seconds() >= deadline) break;
    const double up = std::exp(-1.0 / (t0 * std::exp(ratio * double(s))));
    const double k32 = double(cur->c32.size());
    const double kn = up * double(cur->c22.size() + cur->c44.size());
    const double total = k32 + kn + up * double(cur->c23.size());
    if (total <= 0) break;
    const double u = rng.random() * total;
    if (u < k32) {
      Cand32 c = cur->c32[size_t(rng.below(int64_t(cur->c32.size())))];
      cur->flip32(c);
      ++res.flips_32;
    } else if (u < k32 + kn) {
      size_t i = size_t(rng.below(int64_t(cur->c22.size() + cur->c44.size())));
      if (i < cur->c22.size()) {
        CandN c = cur->c22[i];
        cur->flip22(c);
      } else {
        CandN c = cur->c44[i - cur->c22.size()];
        cur->flip44(c);
      }
    } else {
      if (cur_is_best) {
        if (best)
          *best = *cur;
        else
          best = clone(*cur, ctx);
        cur_is_best = false;
      }
      Cand23 c = cur->c23[size_t(rng.below(int64_t(cur->c23.size())))];
      cur->flip23(c);
      ++res.flips_23;
    }
    const int64_t e = cur->internal_edges();
    if (e < best_e) {
      best_e = e;
      res.best_at = s + 1;
      cur_is_best = true;
    }
  }
  res.best = cur_is_best ? cur : best;
  res.steps = s;
  return res;
}

GenStats Anneal::evolve(Population& pop) const {
  int64_t n23 = 0, n32 = 0;
  for (size_t i = 0; i < pop.size(); ++i) {
    AnnealResult r = walk(pop.clone(*pop.member(i)), pop.rng, Population::clone_into, &pop);
    n23 += r.flips_23;
    n32 += r.flips_32;
    pop.set_member(i, r.best);
  }
  pop.note_best();
  return pop.stats(n23, n32);
}

}  // namespace mintet

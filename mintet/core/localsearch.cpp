#include "localsearch.hpp"

#include <algorithm>
#include <memory>
#include <stdexcept>

namespace mintet {

LocalSearch::LocalSearch(const LocalSearchParams& p) : params(p) {
  if (p.block < 1) throw std::invalid_argument("block must be at least 1 flip");
  if (p.flips < 0 || p.kick < 0 || p.restart < 0) throw std::invalid_argument("flips, kick and restart must be >= 0");
}

std::vector<GenStats> LocalSearch::evolve(Population& pop, const Observer& observe) const {
  const int64_t flips = params.flips, block = params.block, target = params.target;
  Rng& rng = pop.rng;
  auto cur = std::make_shared<Tetra>(*pop.member(0));
  TetraPtr best = std::make_shared<Tetra>(*cur);
  const uint64_t n = uint64_t(cur->n());
  const int64_t g0 = pop.generation;
  std::vector<GenStats> rows;
  bool stopped = false;
  auto row = [&](int64_t g, int64_t f23, int64_t f32) {
    const int64_t e = cur->internal_edges();
    rows.push_back(GenStats{g0 + g, best->internal_edges(), e, double(e), 1, f23, f32, 0, 0});
    stopped = observe && observe(rows.back());
  };
  std::vector<uint64_t> tabu;
  int64_t n23 = 0, n32 = 0, done = 0, rows_made = 0, best_at = 0;
  int64_t stale = 0;
  auto is_tabu = [&](uint64_t ec) { return std::find(tabu.begin(), tabu.end(), ec) != tabu.end(); };
  while (!stopped && done < flips && !(target >= 0 && best->internal_edges() <= target)) {
    // How many 3-2 candidates the tabu list leaves.
    size_t blocked = 0;
    for (uint64_t ec : tabu) {
      const EdgeRec* e = cur->edges.find(ec);
      blocked += e && e->pos32 >= 0;
    }
    if (cur->c32.size() > blocked) {
      // Uniform over the free candidates, by rejection.
      size_t i;
      do i = size_t(rng.below(int64_t(cur->c32.size())));
      while (is_tabu(cur->c32[i].code));
      Cand32 c = cur->c32[i];
      cur->flip32(c);
      ++n32;
    } else if (!cur->c23.empty()) {
      if (stale >= params.restart) {
        cur = std::make_shared<Tetra>(*best);
        stale = 0;
      }
      tabu.clear();
      for (int64_t k = 0; k < params.kick && !cur->c23.empty(); ++k) {
        Cand23 c = cur->c23[size_t(rng.below(int64_t(cur->c23.size())))];
        cur->flip23(c);
        tabu.push_back(uint64_t(c.d) * n + uint64_t(c.e));
        ++n23;
        ++done;
      }
      ++stale;
      continue;
    } else {
      break;
    }
    ++done;
    if (cur->internal_edges() < best->internal_edges()) {
      best = std::make_shared<Tetra>(*cur);
      best_at = done;
      stale = 0;
    }
    if (done / block > rows_made) {
      rows_made = done / block;
      row(rows_made, n23, n32);
      n23 = n32 = 0;
    }
  }
  if (!stopped && (n23 || n32)) row(rows_made + 1, n23, n32);
  pop.set_member(0, best);
  pop.generation = rows.empty() ? g0 : rows.back().generation;
  if (best->internal_edges() < pop.best_ever->internal_edges()) {
    pop.best_ever = best;
    pop.best_generation = g0 + (best_at + block - 1) / block;
  }
  return rows;
}

}  // namespace mintet

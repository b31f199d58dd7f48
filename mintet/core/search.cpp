#include "search.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace mintet {

size_t choose_ranked(const Tetra& t, int kind, Rng& rng) {
  const std::vector<int32_t>& deg = t.degree;
  std::vector<std::pair<uint64_t, size_t>> best;  // (code, index)
  if (kind == k23) {
    int64_t top = -1;
    for (size_t i = 0; i < t.c23.size(); ++i) {
      int64_t s = deg[size_t(t.c23[i].d)] + deg[size_t(t.c23[i].e)];
      if (s > top) {
        top = s;
        best.clear();
      }
      if (s == top) best.emplace_back(t.c23[i].code, i);
    }
  } else {
    int64_t top = INT64_MAX;
    for (size_t i = 0; i < t.c32.size(); ++i) {
      int64_t s = deg[size_t(t.c32[i].d)] + deg[size_t(t.c32[i].e)];
      if (s < top) {
        top = s;
        best.clear();
      }
      if (s == top) best.emplace_back(t.c32[i].code, i);
    }
  }
  // Candidate-set order depends on history; ties are broken by code.
  std::sort(best.begin(), best.end());
  return best[size_t(rng.below(int64_t(best.size())))].second;
}

FlipKind mutate(Tetra& t, Rng& rng, double p32, bool ranking) {
  const bool neutral = t.P->degenerate && (t.c22.size() + t.c44.size()) > 0;
  if (neutral && (rng.random() < kPNeutral || (t.c23.empty() && t.c32.empty()))) {
    const size_t m22 = t.c22.size();
    size_t i = size_t(rng.below(int64_t(m22 + t.c44.size())));
    if (i < m22) {
      CandN c = t.c22[i];
      t.flip22(c);
      return k22;
    }
    CandN c = t.c44[i - m22];
    t.flip44(c);
    return k44;
  }
  int kind = rng.random() < p32 ? k32 : k23;
  if (kind == k32 && t.c32.empty()) kind = k23;
  else if (kind == k23 && t.c23.empty()) kind = k32;
  if (kind == k32) {
    if (t.c32.empty()) return kNone;
    size_t i = ranking ? choose_ranked(t, k32, rng) : size_t(rng.below(int64_t(t.c32.size())));
    Cand32 c = t.c32[i];
    t.flip32(c);
    return k32;
  }
  if (t.c23.empty()) return kNone;
  size_t i = ranking ? choose_ranked(t, k23, rng) : size_t(rng.below(int64_t(t.c23.size())));
  Cand23 c = t.c23[i];
  t.flip23(c);
  return k23;
}

// -- the GA ------------------------------------------------------------------

Population::Population(std::vector<TetraPtr> members_, const GAParams& params_, Rng rng_)
    : members(std::move(members_)), params(params_), rng(rng_) {
  fit.reserve(members.size());
  for (const auto& m : members) fit.push_back(m->internal_edges());
  best_ever = members[size_t(std::min_element(fit.begin(), fit.end()) - fit.begin())];
}

TetraPtr Population::clone(const Tetra& t) {
  if (spare_.empty()) return std::make_shared<Tetra>(t);
  TetraPtr p = std::move(spare_.back());
  spare_.pop_back();
  *p = t;  // vectors keep their capacity: a copy without allocation
  return p;
}

void Population::set_member(size_t i, TetraPtr t) {
  fit[i] = t->internal_edges();
  members[i] = std::move(t);
}

std::vector<size_t> Population::ranking() const {
  std::vector<size_t> order(fit.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return fit[a] < fit[b]; });
  return order;
}

GenStats Population::stats(int64_t f23, int64_t f32, int64_t cx, int64_t att) const {
  std::vector<uint64_t> keys;
  keys.reserve(members.size());
  for (const auto& m : members) keys.push_back(m->zkey);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  int64_t sum = 0;
  for (int64_t f : fit) sum += f;
  return GenStats{generation,
                  *std::min_element(fit.begin(), fit.end()),
                  *std::max_element(fit.begin(), fit.end()),
                  double(sum) / double(fit.size()),
                  int64_t(keys.size()),
                  f23,
                  f32,
                  cx,
                  att};
}

void Population::note_best() {
  size_t b = size_t(std::min_element(fit.begin(), fit.end()) - fit.begin());
  if (fit[b] < best_ever->internal_edges()) {
    best_ever = members[b];
    best_generation = generation;
  }
}

GenStats Population::step() {
  const size_t size = members.size();
  const std::vector<size_t> order = ranking();
  std::vector<TetraPtr> next;
  next.reserve(size);
  for (size_t i = 0; i < size_t(params.elitism) && i < size; ++i) next.push_back(members[order[i]]);
  // Roulette wheel: weight worst - e + 1, so the worst keeps weight 1.
  const int64_t worst = *std::max_element(fit.begin(), fit.end());
  std::vector<double> cum(size);
  double total = 0;
  for (size_t i = 0; i < size; ++i) {
    total += double(worst - fit[i] + 1);
    cum[i] = total;
  }
  auto pick = [&]() {
    double u = rng.random() * total;
    size_t i = size_t(std::upper_bound(cum.begin(), cum.end(), u) - cum.begin());
    return std::min(i, size - 1);
  };
  int64_t n23 = 0, n32 = 0, attempts = 0, effective = 0;
  while (next.size() < size) {
    TetraPtr p1 = members[pick()];
    TetraPtr p2 = members[pick()];
    TetraPtr kids[2];
    bool fresh;
    if (rng.random() < params.crossover_rate) {
      ++attempts;
      Crossed x = crossover(
          p1, p2, rng, params.region_limit,
          [](const Tetra& t, void* self) { return static_cast<Population*>(self)->clone(t); }, this);
      effective += x.effective;
      kids[0] = x.child1;
      kids[1] = x.child2;
      fresh = true;
    } else {
      kids[0] = p1;
      kids[1] = p2;
      fresh = false;
    }
    for (int k = 0; k < 2 && next.size() < size; ++k) {
      TetraPtr t = kids[k];
      if (rng.random() < params.mutation_rate) {
        if (!fresh) t = clone(*t);
        FlipKind kind = mutate(*t, rng, params.flip_rate, params.ranking);
        n23 += kind == k23;
        n32 += kind == k32;
      }
      next.push_back(std::move(t));
    }
  }
  // Members that left the population and are held by nobody else are reused.
  for (TetraPtr& old : members)
    if (old.use_count() == 1) spare_.push_back(std::move(old));
  members = std::move(next);
  for (size_t i = 0; i < size; ++i) fit[i] = members[i]->internal_edges();
  ++generation;
  note_best();
  return stats(n23, n32, effective, attempts);
}

std::vector<TetraPtr> Population::emigrants(int m) const {
  std::vector<size_t> order = ranking();
  std::vector<TetraPtr> out;
  for (int i = 0; i < m && size_t(i) < order.size(); ++i) out.push_back(members[order[size_t(i)]]);
  return out;
}

int Population::immigrate(const std::vector<TetraPtr>& migrants) {
  std::vector<size_t> order = ranking();
  std::vector<char> elite(members.size(), 0);
  for (size_t i = 0; i < size_t(params.elitism) && i < order.size(); ++i) elite[order[i]] = 1;
  std::vector<TetraPtr> sorted(migrants);
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const TetraPtr& a, const TetraPtr& b) { return a->internal_edges() < b->internal_edges(); });
  int accepted = 0;
  for (const TetraPtr& mig : sorted) {
    int64_t worst = -1;
    size_t at = 0;
    for (size_t i = 0; i < members.size(); ++i)
      if (!elite[i] && fit[i] >= worst) {  // max by (fit, index)
        worst = fit[i];
        at = i;
      }
    if (worst < 0) break;
    if (mig->internal_edges() < worst) {
      set_member(at, mig);
      ++accepted;
    }
  }
  migrants_in += accepted;
  note_best();
  return accepted;
}

// -- local search --------------------------------------------------------------

LocalSearchResult local_search(const Tetra& start, Rng& rng, int64_t flips, int kick, int restart, int block,
                               int64_t target) {
  LocalSearchResult res;
  auto cur = std::make_shared<Tetra>(start);
  res.best = std::make_shared<Tetra>(*cur);
  const uint64_t n = uint64_t(start.n());
  auto row = [&](int64_t g, int64_t f23, int64_t f32) {
    res.history.push_back(SearchRow{g, res.best->internal_edges(), cur->internal_edges(), f23, f32});
  };
  row(0, 0, 0);
  std::vector<uint64_t> tabu;
  int64_t n23 = 0, n32 = 0, done = 0, rows = 0;
  int stale = 0;
  auto is_tabu = [&](uint64_t ec) { return std::find(tabu.begin(), tabu.end(), ec) != tabu.end(); };
  while (done < flips && !(target >= 0 && res.best->internal_edges() <= target)) {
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
      if (stale >= restart) {
        cur = std::make_shared<Tetra>(*res.best);
        stale = 0;
      }
      tabu.clear();
      for (int k = 0; k < kick && !cur->c23.empty(); ++k) {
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
    if (cur->internal_edges() < res.best->internal_edges()) {
      res.best = std::make_shared<Tetra>(*cur);
      res.best_at = done;
      stale = 0;
    }
    if (done / block > rows) {
      rows = done / block;
      row(rows, n23, n32);
      n23 = n32 = 0;
    }
  }
  if (n23 || n32) row(rows + 1, n23, n32);
  res.flips = done;
  return res;
}

// -- simulated annealing -------------------------------------------------------

AnnealResult anneal(TetraPtr cur, Rng& rng, int64_t steps, double t0, double t1, int64_t target, Cloner clone,
                    void* ctx) {
  AnnealResult res;
  TetraPtr best;  // the best state once the chain has left it (else cur is the best)
  int64_t best_e = cur->internal_edges();
  bool cur_is_best = true;  // the best is copied lazily, just before leaving it uphill
  const double ratio = steps > 0 ? std::log(t1 / t0) / double(steps) : 0.0;
  int64_t s = 0;
  for (; s < steps; ++s) {
    if (target >= 0 && best_e <= target) break;
    const double up = std::exp(-1.0 / (t0 * std::exp(ratio * double(s))));
    const double k32 = double(cur->c32.size());
    const double kn = double(cur->c22.size() + cur->c44.size());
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

// -- the memetic algorithm -----------------------------------------------------

GenStats memetic_step(Population& pop, const MemeticParams& mp) {
  const size_t size = pop.members.size();
  Rng& rng = pop.rng;
  auto cloner = [](const Tetra& t, void* self) { return static_cast<Population*>(self)->clone(t); };
  auto tournament = [&]() {
    size_t i = size_t(rng.below(int64_t(size))), j = size_t(rng.below(int64_t(size)));
    return pop.fit[j] < pop.fit[i] ? j : i;
  };
  const int64_t target = pop.params.target;
  int64_t n23 = 0, n32 = 0, attempts = 0, effective = 0;
  const size_t a = tournament(), b = tournament();
  std::vector<TetraPtr> kids;
  if (size >= 2 && a != b && rng.random() < mp.crossover_rate) {
    ++attempts;
    Crossed x = crossover(pop.members[a], pop.members[b], rng, pop.params.region_limit, cloner, &pop);
    effective += x.effective;
    kids = {x.child1, x.child2};
  } else {
    kids = {pop.clone(*pop.members[a])};
  }
  const int64_t before = pop.best_ever->internal_edges();
  for (TetraPtr& kid : kids) {
    AnnealResult r = anneal(kid, rng, mp.improve, mp.t_hot, mp.t_cold, target, cloner, &pop);
    n23 += r.flips_23;
    n32 += r.flips_32;
    kid = r.best;
    // Replacement: distinct chromosomes only; the best member is never replaced.
    bool present = false;
    for (const auto& m : pop.members) present |= m->zkey == kid->zkey;
    if (present) continue;
    size_t keep = size_t(std::min_element(pop.fit.begin(), pop.fit.end()) - pop.fit.begin());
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
  pop.note_best_public();
  pop.stale = pop.best_ever->internal_edges() < before ? 0 : pop.stale + 1;
  if (mp.restart > 0 && pop.stale >= mp.restart && size > 1) {
    // Restart: every member but the best anneals again from the best, starting hot.
    size_t keep = size_t(std::min_element(pop.fit.begin(), pop.fit.end()) - pop.fit.begin());
    for (size_t i = 0; i < size; ++i) {
      if (i == keep) continue;
      AnnealResult r = anneal(pop.clone(*pop.members[keep]), rng, mp.improve, mp.restart_hot, mp.t_cold, target,
                              cloner, &pop);
      n23 += r.flips_23;
      n32 += r.flips_32;
      pop.set_member(i, r.best);
    }
    pop.note_best_public();
    pop.stale = 0;
    ++pop.restarts;
  }
  return pop.stats(n23, n32, effective, attempts);
}

}  // namespace mintet

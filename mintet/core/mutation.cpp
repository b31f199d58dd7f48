#include "mutation.hpp"

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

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

}  // namespace mintet

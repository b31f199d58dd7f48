#include "mutation.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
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

Flip choose_flip(const Tetra& t, Rng& rng, double p32, bool ranking) {
  Flip f;
  const bool neutral = t.P->degenerate && (t.c22.size() + t.c44.size()) > 0;
  if (neutral && (rng.random() < kPNeutral || (t.c23.empty() && t.c32.empty()))) {
    const size_t m22 = t.c22.size();
    size_t i = size_t(rng.below(int64_t(m22 + t.c44.size())));
    f.kind = i < m22 ? k22 : k44;
    f.cn = i < m22 ? t.c22[i] : t.c44[i - m22];
    return f;
  }
  int kind = rng.random() < p32 ? k32 : k23;
  if (kind == k32 && t.c32.empty()) kind = k23;
  else if (kind == k23 && t.c23.empty()) kind = k32;
  if (kind == k32) {
    if (t.c32.empty()) return f;
    size_t i = ranking ? choose_ranked(t, k32, rng) : size_t(rng.below(int64_t(t.c32.size())));
    f.kind = k32;
    f.c32 = t.c32[i];
    return f;
  }
  if (t.c23.empty()) return f;
  size_t i = ranking ? choose_ranked(t, k23, rng) : size_t(rng.below(int64_t(t.c23.size())));
  f.kind = k23;
  f.c23 = t.c23[i];
  return f;
}

void make_flip(Tetra& t, const Flip& f) {
  switch (f.kind) {
    case k23: t.flip23(f.c23); break;
    case k32: t.flip32(f.c32); break;
    case k22: t.flip22(f.cn); break;
    case k44: t.flip44(f.cn); break;
    case kNone: break;
  }
}

FlipKind mutate(Tetra& t, Rng& rng, double p32, bool ranking) {
  const Flip f = choose_flip(t, rng, p32, ranking);
  make_flip(t, f);
  return f.kind;
}

int64_t edge_change(const Flip& f) { return f.kind == k23 ? 1 : f.kind == k32 ? -1 : 0; }

uint64_t zkey_after(const Tetra& t, const Flip& f) {
  if (f.kind == k23) return t.zkey ^ five_key(t.n(), f.c23.a, f.c23.b, f.c23.c, f.c23.d, f.c23.e);
  if (f.kind == k32) return t.zkey ^ five_key(t.n(), f.c32.a, f.c32.b, f.c32.c, f.c32.d, f.c32.e);
  throw std::logic_error("zkey_after: only 2-3 and 3-2 flips are deferred");
}

}  // namespace mintet

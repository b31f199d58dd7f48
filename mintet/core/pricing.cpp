#include "pricing.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <queue>
#include <stdexcept>
#include <thread>

#include "predicates.hpp"

namespace mintet {

Ranks::Ranks(int n_) : n(n_), t3(size_t(n_) + 1, 0), t4(size_t(n_) + 1, 0), p2(size_t(n_) + 1, 0) {
  for (int x = 0; x < n; ++x) {
    const int64_t m = n - 1 - x;  // elements after x
    p2[size_t(x) + 1] = p2[size_t(x)] + m;
    t3[size_t(x) + 1] = t3[size_t(x)] + m * (m - 1) / 2;
    t4[size_t(x) + 1] = t4[size_t(x)] + m * (m - 1) * (m - 2) / 6;
  }
}

namespace {

using Cand = std::pair<int64_t, int64_t>;  // (D, column): the order the candidates are chosen in

struct Local {
  __int128 neg = 0;
  int64_t columns = 0, pruned = 0;
  std::priority_queue<Cand> heap;  // the k smallest so far, the largest on top
  std::vector<int64_t> below;
};

// Signs of sorted quadruples: a static filter over the whole set first (one
// comparison), then the per-quadruple filter and the exact fallback.
struct Signs {
  const double* xyz;
  double bound;   // for orient_det, Shewchuk's form
  double nbound;  // for the normal form below
  Signs(int n, const double* p) : xyz(p) {
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) lo[k] = hi[k] = p[k];
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], p[3 * size_t(i) + size_t(k)]);
        hi[k] = std::max(hi[k], p[3 * size_t(i) + size_t(k)]);
      }
    // A bound of 0 means "cannot certify": make it infinite, so that no float value passes it.
    const double inf = std::numeric_limits<double>::infinity();
    bound = static_orient_bound(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    if (!(bound > 0.0)) bound = inf;
    // The normal form ((b-a) x (c-a)) . (d-a): every difference, product and sum
    // rounds once, so its error is below 8 eps times the permanent (three
    // rounding levels to the normal's entries, one product, two sums, each
    // relative to terms bounded by the permanent <= 6 ex ey ez); 12 eps leaves
    // room for the second-order terms.  Shewchuk's bound is 7 eps for his form.
    const double eps = 1.1102230246251565e-16;
    const double b = 12.0 * eps * 6.0 * (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]) * (1.0 + 1e-10);
    nbound = (b >= 1e-270 && std::isfinite(b)) ? b : inf;  // underflow or overflow: never certify
  }
  const double* at(int v) const { return xyz + 3 * size_t(v); }
  int operator()(int a, int b, int c, int d) const {
    const double *pa = at(a), *pb = at(b), *pc = at(c), *pd = at(d);
    const double det = orient_det(pa, pb, pc, pd);  // = -det[b-a, c-a, d-a]
    if (det > bound) return -1;
    if (-det > bound) return 1;
    return orient(pa, pb, pc, pd);
  }
  // The triangle abc's normal (b - a) x (c - a), for signs of many d at once.
  void normal(int a, int b, int c, double* nrm) const {
    const double *pa = at(a), *pb = at(b), *pc = at(c);
    const double ux = pb[0] - pa[0], uy = pb[1] - pa[1], uz = pb[2] - pa[2];
    const double vx = pc[0] - pa[0], vy = pc[1] - pa[1], vz = pc[2] - pa[2];
    nrm[0] = uy * vz - uz * vy;
    nrm[1] = uz * vx - ux * vz;
    nrm[2] = ux * vy - uy * vx;
  }
  // sign det[b-a, c-a, d-a] given abc's normal: one dot product when the static bound decides.
  int side(int a, int b, int c, int d, const double* nrm) const {
    const double *pa = at(a), *pd = at(d);
    const double det = nrm[0] * (pd[0] - pa[0]) + nrm[1] * (pd[1] - pa[1]) + nrm[2] * (pd[2] - pa[2]);
    if (det > nbound) return 1;
    if (-det > nbound) return -1;
    return (*this)(a, b, c, d);
  }
};

bool contains(const int64_t* sorted, size_t count, int64_t x) {
  return count && std::binary_search(sorted, sorted + count, x);
}

}  // namespace

PricingResult price(int n, const double* xyz, const int64_t* W, const PricingQuery& q) {
  if (n < 4) return PricingResult{};
  const Ranks R(n);
  const int hi_first = q.first_hi < 0 ? n : std::min(q.first_hi, n);
  // The largest D anything asks for: D < 0 always (the bound term).
  __int128 T = -1;
  if (q.k_best > 0) T = std::max<__int128>(T, __int128(-q.tol) - 1);
  if (q.want_below) T = std::max<__int128>(T, q.threshold);
  const __int128 one = q.one;
  // Maxima of |W| over the triangles on each edge and on each vertex.
  std::vector<int64_t> Me, Mv;
  if (q.prune) {
    Me.assign(size_t(n) * size_t(n), 0);
    Mv.assign(size_t(n), 0);
    int64_t r = 0;
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b)
        for (int c = b + 1; c < n; ++c, ++r) {
          const int64_t w = std::llabs(W[r]);
          if (!w) continue;
          int64_t* e[3] = {&Me[size_t(a) * n + b], &Me[size_t(a) * n + c], &Me[size_t(b) * n + c]};
          for (int64_t* m : e) *m = std::max(*m, w);
          for (int v : {a, b, c}) Mv[size_t(v)] = std::max(Mv[size_t(v)], w);
        }
  }
  std::vector<std::pair<int, int>> pairs;
  for (int a = std::max(0, q.first_lo); a < hi_first && a + 3 < n; ++a)
    for (int b = a + 1; b + 2 < n; ++b) pairs.emplace_back(a, b);
  const Signs sign(n, xyz);
  const int threads = std::max(1, std::min(q.threads, 256));
  std::vector<Local> locals(static_cast<size_t>(threads));
  std::atomic<size_t> next{0};
  const size_t k = q.k_best > 0 ? size_t(q.k_best) : 0;

  auto work = [&](Local& L) {
    for (size_t i; (i = next.fetch_add(1)) < pairs.size();) {
      const int a = pairs[i].first, b = pairs[i].second;
      const int64_t m_ab = q.prune ? Me[size_t(a) * n + b] : 0;
      if (q.prune && one - (__int128(2) * m_ab + Mv[size_t(a)] + Mv[size_t(b)]) > T) {
        const int64_t rest = n - 1 - b;
        L.pruned += rest * (rest - 1) / 2;
        continue;
      }
      for (int c = b + 1; c + 1 < n; ++c) {
        const int64_t w_abc = W[R.triple(a, b, c)];
        if (q.prune && one - (__int128(std::llabs(w_abc)) + m_ab + Me[size_t(a) * n + c] + Me[size_t(b) * n + c]) > T) {
          L.pruned += n - 1 - c;
          continue;
        }
        // The triangles abd, acd, bcd and the column abcd all have consecutive ranks in d.
        const int64_t* w_abd = W + R.triple(a, b, c + 1);
        const int64_t* w_acd = W + R.triple(a, c, c + 1);
        const int64_t* w_bcd = W + R.triple(b, c, c + 1);
        int64_t col = R.quad(a, b, c, c + 1);
        double nrm[3];
        sign.normal(a, b, c, nrm);
        for (int d = c + 1; d < n; ++d, ++col, ++w_abd, ++w_acd, ++w_bcd) {
          const int s = sign.side(a, b, c, d, nrm);
          if (!s) continue;
          ++L.columns;
          const int64_t v = w_abc - *w_abd + *w_acd - *w_bcd;  // |v| <= 2^62: no overflow
          const int64_t D = q.one - (s > 0 ? v : -v);
          if (D < 0) L.neg += D;
          if (k && D < -q.tol) {
            const Cand cand(D, col);
            if ((L.heap.size() < k || cand < L.heap.top()) && !contains(q.present, q.n_present, col)) {
              L.heap.push(cand);
              if (L.heap.size() > k) L.heap.pop();
            }
          }
          if (q.want_below && D <= q.threshold) L.below.push_back(col);
        }
      }
    }
  };
  if (threads == 1) {
    work(locals[0]);
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(work, std::ref(locals[size_t(t)]));
    for (auto& th : pool) th.join();
  }
  PricingResult out;
  for (Local& L : locals) {
    out.neg_total += L.neg;
    out.columns += L.columns;
    out.pruned += L.pruned;
    for (; !L.heap.empty(); L.heap.pop()) out.best.push_back(L.heap.top());
    out.below.insert(out.below.end(), L.below.begin(), L.below.end());
  }
  std::sort(out.best.begin(), out.best.end());
  if (out.best.size() > k) out.best.resize(k);
  std::sort(out.below.begin(), out.below.end());
  return out;
}

std::vector<int64_t> rich_columns(int n, const std::vector<std::pair<int, int>>& edges, int k_min) {
  if (k_min < 3) throw std::invalid_argument("rich_columns needs k_min >= 3");
  // Three edges of a 4-subset always include two that share a vertex v: the
  // subset is {v, x, y, d} with vx, vy hull edges, for some d.
  std::vector<std::vector<int>> adj(static_cast<size_t>(n));
  std::vector<uint8_t> is_edge(size_t(n) * size_t(n), 0);
  for (auto [u, w] : edges) {
    if (u < 0 || w < 0 || u >= n || w >= n || u == w) throw std::invalid_argument("an edge refers to a point outside 0..n-1");
    if (!is_edge[size_t(u) * n + w]) {
      adj[size_t(u)].push_back(w);
      adj[size_t(w)].push_back(u);
    }
    is_edge[size_t(u) * n + w] = is_edge[size_t(w) * n + u] = 1;
  }
  const Ranks R(n);
  std::vector<int64_t> out;
  for (int v = 0; v < n; ++v) {
    const auto& nb = adj[size_t(v)];
    for (size_t i = 0; i < nb.size(); ++i)
      for (size_t j = i + 1; j < nb.size(); ++j)
        for (int d = 0; d < n; ++d) {
          int q[4] = {v, nb[i], nb[j], d};
          if (d == v || d == nb[i] || d == nb[j]) continue;
          std::sort(q, q + 4);
          int cnt = 0;
          for (int x = 0; x < 4; ++x)
            for (int y = x + 1; y < 4; ++y) cnt += is_edge[size_t(q[x]) * n + q[y]];
          if (cnt >= k_min) out.push_back(R.quad(q[0], q[1], q[2], q[3]));
        }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<int8_t> quad_signs(int n, const double* xyz, const int64_t* quads, size_t count) {
  const Signs sign(n, xyz);
  std::vector<int8_t> out(count);
  for (size_t i = 0; i < count; ++i) {
    const int64_t* r = quads + 4 * i;
    for (int k = 0; k < 4; ++k)
      if (r[k] < 0 || r[k] >= n) throw std::invalid_argument("a 4-subset refers to a point outside 0..n-1");
    // The exact sign does not depend on the filter's argument order; sort for the static filter's sake.
    int q[4] = {int(r[0]), int(r[1]), int(r[2]), int(r[3])};
    int parity = 1;
    for (int x = 0; x < 4; ++x)
      for (int y = 0; y + 1 < 4 - x; ++y)
        if (q[y] > q[y + 1]) {
          std::swap(q[y], q[y + 1]);
          parity = -parity;
        }
    out[i] = (q[0] == q[1] || q[1] == q[2] || q[2] == q[3]) ? 0 : int8_t(parity * sign(q[0], q[1], q[2], q[3]));
  }
  return out;
}

}  // namespace mintet

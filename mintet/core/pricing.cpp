#include "pricing.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <thread>
#include <type_traits>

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

// One thread's findings.  Its columns come in increasing order (pairs are taken in
// order, columns within a pair increase), so a candidate tied with the k-th best
// so far on D ranks after it and can be dropped: the buffer keeps every (D, column)
// with D < cut, and when it holds 2k it is cut back to the k best.
struct Local {
  struct Per {
    __int128 neg = 0;
    std::vector<Cand> best;
    int64_t cut = std::numeric_limits<int64_t>::max();
  };
  std::vector<Per> per;
  int64_t columns = 0, pruned = 0;
  std::vector<int64_t> below;

  static void offer(Per& P, int64_t D, int64_t col, size_t k) {
    P.best.emplace_back(D, col);
    if (P.best.size() >= 2 * k) {
      std::nth_element(P.best.begin(), P.best.begin() + std::ptrdiff_t(k - 1), P.best.end());
      P.best.resize(k);
      P.cut = std::max_element(P.best.begin(), P.best.end())->first;
    }
  }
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

PruneTables prune_tables(int n, const PricingQuery& q) {
  const size_t nt = q.tables.size();
  PruneTables t;
  t.Me.resize(nt);
  t.Mv.resize(nt);
  for (size_t j = 0; j < nt; ++j) {
    t.Me[j].assign(size_t(n) * size_t(n), 0);
    t.Mv[j].assign(size_t(n), 0);
    const int64_t* W = q.tables[j];
    int64_t r = 0;
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b)
        for (int c = b + 1; c < n; ++c, ++r) {
          const int64_t w = std::llabs(W[r]);
          if (!w) continue;
          // The scan bounds a triangle through its own first edge and first vertex only (pricing.hpp).
          t.Me[j][size_t(a) * n + b] = std::max(t.Me[j][size_t(a) * n + b], w);
          t.Mv[j][size_t(a)] = std::max(t.Mv[j][size_t(a)], w);
        }
  }
  return t;
}

PricingResult price(int n, const double* xyz, const PricingQuery& q, const PruneTables* tables) {
  const size_t m = q.duals.size(), nt = q.tables.size();
  PricingResult out;
  out.duals.resize(m);
  if (n < 4 || m == 0) return out;
  for (const DualSpec& d : q.duals)
    if (d.base0 < 0 || size_t(d.base0) >= nt || d.base1 >= int(nt) || d.base1 < -1)
      throw std::invalid_argument("price: a dual refers to a table the query does not have");
  const Ranks R(n);
  const int hi_first = q.first_hi < 0 ? n : std::min(q.first_hi, n);
  // Per dual: the largest D anything asks for (D < 0 always: the bound term), and the
  // largest D that is reported (candidates: D < -tol; selection: D <= threshold).
  std::vector<__int128> T(m, -1);
  std::vector<int64_t> report(m, std::numeric_limits<int64_t>::min());
  std::vector<size_t> k(m, 0);
  for (size_t j = 0; j < m; ++j) {
    const DualSpec& dj = q.duals[j];
    k[j] = dj.k_best > 0 ? size_t(dj.k_best) : 0;
    if (k[j]) {
      T[j] = std::max<__int128>(T[j], __int128(-dj.tol) - 1);
      report[j] = -dj.tol - 1;
    }
    if (j == 0 && q.want_below) {
      T[j] = std::max<__int128>(T[j], q.threshold);
      report[j] = std::max(report[j], q.threshold);
    }
  }
  PruneTables own;
  if (q.prune && !tables) {
    own = prune_tables(n, q);
    tables = &own;
  }
  if (q.prune && (tables->Me.size() != nt || tables->Mv.size() != nt))
    throw std::invalid_argument("price: the prune tables are not those of this query's tables");
  std::vector<const int64_t*> Me(nt, nullptr), Mv(nt, nullptr);
  for (size_t b = 0; q.prune && b < nt; ++b) {
    Me[b] = tables->Me[b].data();
    Mv[b] = tables->Mv[b].data();
  }
  // Dual j's bound from its tables' bounds x[base]: |p0| x[base0] + |p1| x[base1].
  auto combined = [&](const DualSpec& d, const __int128* x) {
    __int128 v = __int128(d.p0 < 0 ? -d.p0 : d.p0) * x[d.base0];
    if (d.base1 >= 0) v += __int128(d.p1 < 0 ? -d.p1 : d.p1) * x[d.base1];
    return v;
  };
  std::vector<std::pair<int, int>> pairs;
  for (int a = std::max(0, q.first_lo); a < hi_first && a + 3 < n; ++a)
    for (int b = a + 1; b + 2 < n; ++b) pairs.emplace_back(a, b);
  const Signs sign(n, xyz);
  const int threads = std::max(1, std::min(q.threads, 256));
  std::vector<Local> locals(static_cast<size_t>(threads));
  for (Local& L : locals) L.per.resize(m);
  std::atomic<size_t> next{0};

  // Two instantiations: dual j = table j (price_many's duals, the plain loop) or combinations.
  auto work = [&](Local& L, auto combos) {
    constexpr bool kCombos = decltype(combos)::value;
    std::vector<int64_t> w_abc(nt), v(nt);
    std::vector<const int64_t*> w_abd(nt), w_acd(nt), w_bcd(nt);
    std::vector<__int128> x(nt);
    std::vector<uint8_t> live(m);  // per triangle: the duals that can report or add to the sum
    for (size_t i; (i = next.fetch_add(1)) < pairs.size();) {
      const int a = pairs[i].first, b = pairs[i].second;
      if (q.prune) {
        for (size_t t = 0; t < nt; ++t) x[t] = __int128(2) * Me[t][size_t(a) * n + b] + Mv[t][size_t(a)] + Mv[t][size_t(b)];
        bool any = false;
        for (size_t j = 0; j < m && !any; ++j) any = q.duals[j].one - combined(q.duals[j], x.data()) <= T[j];
        if (!any) {
          const int64_t rest = n - 1 - b;
          L.pruned += rest * (rest - 1) / 2;
          continue;
        }
      }
      for (int c = b + 1; c + 1 < n; ++c) {
        const int64_t r_abc = R.triple(a, b, c), r_abd = R.triple(a, b, c + 1), r_acd = R.triple(a, c, c + 1),
                      r_bcd = R.triple(b, c, c + 1);
        for (size_t t = 0; t < nt; ++t) {
          const int64_t* W = q.tables[t];
          w_abc[t] = W[r_abc];
          // The triangles abd, acd, bcd and the column abcd all have consecutive ranks in d.
          w_abd[t] = W + r_abd;
          w_acd[t] = W + r_acd;
          w_bcd[t] = W + r_bcd;
          if (q.prune)
            x[t] = __int128(std::llabs(w_abc[t])) + Me[t][size_t(a) * n + b] + Me[t][size_t(a) * n + c] +
                   Me[t][size_t(b) * n + c];
        }
        bool any = false;
        for (size_t j = 0; j < m; ++j) {
          live[j] = !q.prune || q.duals[j].one - combined(q.duals[j], x.data()) <= T[j];
          any = any || live[j];
        }
        if (!any) {
          L.pruned += n - 1 - c;
          continue;
        }
        int64_t col = R.quad(a, b, c, c + 1);
        double nrm[3];
        sign.normal(a, b, c, nrm);
        const double* pa = sign.at(a);
        for (int d = c + 1, off = 0; d < n; ++d, ++col, ++off) {
          // Branch-free on the common path: the signs and reduced costs of random-looking
          // duals are unpredictable; only the rare undecided sign and the rare report branch.
          const double* pd = sign.at(d);
          const double det = nrm[0] * (pd[0] - pa[0]) + nrm[1] * (pd[1] - pa[1]) + nrm[2] * (pd[2] - pa[2]);
          int s = (det > sign.nbound) - (-det > sign.nbound);
          if (__builtin_expect(s == 0, 0)) {
            s = sign(a, b, c, d);
            if (!s) continue;  // coplanar: no column
          }
          ++L.columns;
          if constexpr (kCombos)
            for (size_t t = 0; t < nt; ++t) v[t] = w_abc[t] - w_abd[t][off] + w_acd[t][off] - w_bcd[t][off];  // |v| <= 2^62
          for (size_t j = 0; j < m; ++j) {
            if (!live[j]) continue;  // a pruned dual: every D > T[j] here, nothing to add or report
            const DualSpec& dj = q.duals[j];
            int64_t vj;
            if constexpr (kCombos)
              vj = dj.p0 * v[size_t(dj.base0)] + (dj.base1 >= 0 ? dj.p1 * v[size_t(dj.base1)] : 0);
            else
              vj = w_abc[j] - w_abd[j][off] + w_acd[j][off] - w_bcd[j][off];
            const int64_t D = dj.one - s * vj;
            Local::Per& P = L.per[j];
            P.neg += D < 0 ? D : 0;
            if (__builtin_expect(D <= report[j], 0)) {
              if (k[j] && D < -dj.tol && D < P.cut && !contains(q.present, q.n_present, col))
                Local::offer(P, D, col, k[j]);
              if (j == 0 && q.want_below && D <= q.threshold) L.below.push_back(col);
            }
          }
        }
      }
    }
  };
  bool plain = nt == m;
  for (size_t j = 0; j < m && plain; ++j)
    plain = q.duals[j].base0 == int(j) && q.duals[j].base1 < 0 && q.duals[j].p0 == 1;
  auto run = [&](Local& L) {
    if (plain)
      work(L, std::false_type{});
    else
      work(L, std::true_type{});
  };
  if (threads == 1) {
    run(locals[0]);
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(run, std::ref(locals[size_t(t)]));
    for (auto& th : pool) th.join();
  }
  for (Local& L : locals) {
    out.columns += L.columns;
    out.pruned += L.pruned;
    out.below.insert(out.below.end(), L.below.begin(), L.below.end());
    for (size_t j = 0; j < m; ++j) {
      out.duals[j].neg_total += L.per[j].neg;
      out.duals[j].best.insert(out.duals[j].best.end(), L.per[j].best.begin(), L.per[j].best.end());
    }
  }
  for (size_t j = 0; j < m; ++j) {
    auto& best = out.duals[j].best;
    std::sort(best.begin(), best.end());
    if (best.size() > k[j]) best.resize(k[j]);
  }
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

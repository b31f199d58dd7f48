// Binding of the exact pricing scan (pricing.hpp): plain arrays in, plain arrays out.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <optional>
#include <string>
#include <tuple>

#include <cstdlib>
#include <stdexcept>

#include "pricing.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using Points = nb::ndarray<const double, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using Ints = nb::ndarray<const int64_t, nb::shape<-1>, nb::c_contig, nb::device::cpu>;
using Quads = nb::ndarray<const int64_t, nb::shape<-1, 4>, nb::c_contig, nb::device::cpu>;

constexpr int64_t kLimit = int64_t(1) << 60;  // |W|, one: every reduced cost fits int64

template <class T>
nb::ndarray<nb::numpy, T> to_numpy(std::vector<T> v) {
  auto* heap = new std::vector<T>(std::move(v));
  nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  return nb::ndarray<nb::numpy, T>(heap->data(), {heap->size()}, owner);
}

int checked_n(Points pts) {
  if (pts.shape(0) < 4 || pts.shape(0) > 100000) throw std::invalid_argument("points must be an (n, 3) array, 4 <= n <= 100000");
  return int(pts.shape(0));
}

struct Scan {
  std::vector<std::vector<int64_t>> W;  // dense by triangle rank, one per table
  std::vector<int64_t> W_max;           // max |W| of each table
  mintet::PricingQuery q;
};

void add_table(Scan& sc, const mintet::Ranks& R, Ints rows, Ints values) {
  if (rows.shape(0) != values.shape(0)) throw std::invalid_argument("rows and values must have one length");
  // The duals, dense by triangle rank (the scan reads them at random).
  std::vector<int64_t> W(size_t(R.triples()), 0);
  int64_t top = 0;
  const int64_t *rr = rows.data(), *v = values.data();
  for (size_t i = 0; i < rows.shape(0); ++i) {
    if (rr[i] < 0 || rr[i] >= R.triples()) throw std::invalid_argument("a row is not a triangle rank in 0..C(n, 3)-1");
    if (v[i] > kLimit || v[i] < -kLimit) throw std::invalid_argument("a dual numerator exceeds 2**60 in absolute value");
    W[size_t(rr[i])] = v[i];
    top = std::max(top, v[i] < 0 ? -v[i] : v[i]);
  }
  sc.W.push_back(std::move(W));
  sc.W_max.push_back(top);
}

void add_dual(Scan& sc, int base0, int64_t p0, int base1, int64_t p1, int64_t one, int64_t k_best, int64_t tol) {
  if (one <= 0 || one > kLimit) throw std::invalid_argument("one (the denominator) must be in 1..2**60");
  if (k_best < 0 || tol < 0) throw std::invalid_argument("k_best and tol must be >= 0");
  const int nt = int(sc.W.size());
  if (base0 < 0 || base0 >= nt || base1 < -1 || base1 >= nt || base1 == base0)
    throw std::invalid_argument("a combination must name one or two different tables (base1 = -1: none)");
  // Every v = p0 v[base0] + p1 v[base1] and D then fit in 64 bits (pricing.hpp).
  __int128 size = __int128(p0 < 0 ? -p0 : p0) * sc.W_max[size_t(base0)];
  if (base1 >= 0) size += __int128(p1 < 0 ? -p1 : p1) * sc.W_max[size_t(base1)];
  if (size > kLimit) throw std::invalid_argument("a combination's numerators exceed 2**60 in absolute value");
  mintet::DualSpec d;
  d.base0 = base0;
  d.p0 = p0;
  d.base1 = base1;
  d.p1 = base1 >= 0 ? p1 : 0;
  d.one = one;
  d.k_best = k_best;
  d.tol = tol;
  sc.q.duals.push_back(d);
}

// A scan's duals made ready once (dense tables, the query's thresholds, the prune tables); each
// call of run_scan() scans one range of first vertices.  A split scan (Ray tasks on one worker)
// builds them once.
struct Prepared {
  int n = 0;
  std::vector<double> xyz;
  Scan sc;
  mintet::PruneTables tables;
};

using Combo = std::tuple<int, int64_t, int, int64_t>;  // (base0, p0, base1, p1)
using Combos = std::optional<std::vector<Combo>>;      // none: dual j = table j

void check_present(Ints present) {
  const int64_t* pr = present.data();
  for (size_t i = 1; i < present.shape(0); ++i)
    if (pr[i - 1] >= pr[i]) throw std::invalid_argument("present must be sorted and without repeats");
}

std::unique_ptr<Prepared> prepare(Points pts, std::vector<Ints> rows, std::vector<Ints> values, std::vector<int64_t> ones,
                  std::vector<int64_t> k_best, std::vector<int64_t> tol, nb::object threshold, bool prune,
                  const Combos& combos) {
  const int n = checked_n(pts);
  const mintet::Ranks R(n);
  const size_t nt = rows.size(), m = ones.size();
  if (values.size() != nt || nt == 0) throw std::invalid_argument("rows and values must be lists of one length >= 1");
  std::vector<Combo> cs;
  if (combos) {
    cs = *combos;
  } else {
    for (size_t j = 0; j < nt; ++j) cs.emplace_back(int(j), 1, -1, 0);
  }
  if (k_best.size() != m || tol.size() != m || cs.size() != m || m == 0)
    throw std::invalid_argument("ones, k_best, tol (and combos) must be lists of one length >= 1: one entry per dual");
  auto p = std::make_unique<Prepared>();
  p->n = n;
  p->xyz.assign(pts.data(), pts.data() + 3 * size_t(n));
  for (size_t t = 0; t < nt; ++t) add_table(p->sc, R, rows[t], values[t]);
  for (size_t j = 0; j < m; ++j) {
    auto [b0, p0, b1, p1] = cs[j];
    add_dual(p->sc, b0, p0, b1, p1, ones[j], k_best[j], tol[j]);
  }
  for (auto& W : p->sc.W) p->sc.q.tables.push_back(W.data());
  p->sc.q.want_below = !threshold.is_none();
  p->sc.q.threshold = p->sc.q.want_below ? nb::cast<int64_t>(threshold) : 0;
  p->sc.q.prune = prune;
  if (prune) {
    nb::gil_scoped_release release;
    p->tables = mintet::prune_tables(n, p->sc.q);
  }
  return p;
}

nb::dict run_scan(const Prepared& p, Ints present, int threads, int first_lo, int first_hi) {
  if (threads < 1) throw std::invalid_argument("threads must be >= 1");
  check_present(present);
  mintet::PricingQuery q = p.sc.q;  // a copy: one Prepared may be scanned from several threads
  q.present = present.data();
  q.n_present = present.shape(0);
  q.threads = threads;
  q.first_lo = first_lo;
  q.first_hi = first_hi;
  mintet::PricingResult r;
  {
    nb::gil_scoped_release release;
    r = mintet::price(p.n, p.xyz.data(), q, q.prune ? &p.tables : nullptr);
  }
  nb::list neg_hi, neg_lo, best, best_cost;
  for (auto& dr : r.duals) {
    // The exact 128-bit total as two words: neg_total = neg_hi * 2**64 + neg_lo.
    neg_hi.append(int64_t(dr.neg_total >> 64));
    neg_lo.append(uint64_t(dr.neg_total & ~uint64_t(0)));
    std::vector<int64_t> cols, costs;
    for (auto [D, c] : dr.best) {
      costs.push_back(D);
      cols.push_back(c);
    }
    best.append(to_numpy(std::move(cols)));
    best_cost.append(to_numpy(std::move(costs)));
  }
  nb::dict out;
  out["neg_hi"] = neg_hi;
  out["neg_lo"] = neg_lo;
  out["best"] = best;
  out["best_cost"] = best_cost;
  out["columns"] = r.columns;
  out["pruned"] = r.pruned;
  out["below"] = to_numpy(std::move(r.below));
  return out;
}

nb::dict price_binding(Points pts, Ints rows, Ints values, int64_t one, int64_t k_best, int64_t tol, Ints present,
                       nb::object threshold, bool prune, int threads, int first_lo, int first_hi) {
  auto p = prepare(pts, {rows}, {values}, {one}, {k_best}, {tol}, threshold, prune, std::nullopt);
  nb::dict r = run_scan(*p, present, threads, first_lo, first_hi);
  for (const char* key : {"neg_hi", "neg_lo", "best", "best_cost"}) r[key] = nb::list(r[key])[0];
  return r;
}

nb::dict price_many_binding(Points pts, std::vector<Ints> rows, std::vector<Ints> values, std::vector<int64_t> ones,
                            std::vector<int64_t> k_best, std::vector<int64_t> tol, Ints present, nb::object threshold,
                            bool prune, int threads, int first_lo, int first_hi, Combos combos) {
  return run_scan(*prepare(pts, rows, values, ones, k_best, tol, threshold, prune, combos), present, threads,
                  first_lo, first_hi);
}

}  // namespace

void bind_pricing(nb::module_& m) {
  m.def("price", &price_binding, "points"_a, "rows"_a, "values"_a, "one"_a, "k_best"_a = 0, "tol"_a = 0, "present"_a,
        "threshold"_a = nb::none(), "prune"_a = true, "threads"_a = 1, "first_lo"_a = 0, "first_hi"_a = -1,
        "Exact reduced costs D = one - s (W[abc] - W[abd] + W[acd] - W[bcd]) of every 4-subset (see pricing.hpp), "
        "W = values at the triangle ranks rows (0 elsewhere): "
        "a dict with the sum of the negative D (neg_hi * 2**64 + neg_lo), the k_best most negative columns "
        "with D < -tol not in the sorted array present (best, best_cost), and the columns with D <= threshold "
        "(below).  Releases the GIL and runs on `threads` threads.");
  m.def("price_many", &price_many_binding, "points"_a, "rows"_a, "values"_a, "ones"_a, "k_best"_a, "tol"_a,
        "present"_a, "threshold"_a = nb::none(), "prune"_a = true, "threads"_a = 1, "first_lo"_a = 0,
        "first_hi"_a = -1, "combos"_a = nb::none(),
        "price for several duals in one pass (the signs computed once): rows and values are lists of tables; "
        "combos (default: dual j = table j) a list of (base0, p0, base1, p1), dual j's numerators "
        "p0 W[base0] + p1 W[base1] (base1 = -1: none); ones, k_best and tol one entry per dual; the dict's "
        "neg_hi, neg_lo, best and best_cost are lists, one per dual; below is for the first dual.");
  nb::class_<Prepared>(m, "PricingDuals",
                        "price_many's duals made ready once (dense duals, prune tables), to scan in blocks: "
                        "scan(present, threads, first_lo, first_hi) returns price_many's dict for one range of first "
                        "vertices.  A Ray worker scanning several blocks of one scan builds them once.")
      .def("__init__",
           [](Prepared* self, Points pts, std::vector<Ints> rows, std::vector<Ints> values, std::vector<int64_t> ones,
              std::vector<int64_t> k_best, std::vector<int64_t> tol, nb::object threshold, bool prune,
              Combos combos) {
             new (self) Prepared(std::move(*prepare(pts, rows, values, ones, k_best, tol, threshold, prune, combos)));
           },
           "points"_a, "rows"_a, "values"_a, "ones"_a, "k_best"_a, "tol"_a, "threshold"_a = nb::none(),
           "prune"_a = true, "combos"_a = nb::none())
      .def("scan", &run_scan, "present"_a, "threads"_a = 1, "first_lo"_a = 0, "first_hi"_a = -1,
           "The columns whose first vertex is in [first_lo, first_hi) (first_hi = -1: to n): price_many's dict.");
  m.def("rich_columns",
        [](int n, std::vector<std::pair<int, int>> edges, int k_min) {
          if (n < 4 || n > 100000) throw std::invalid_argument("n must be in 4..100000");
          return to_numpy(mintet::rich_columns(n, edges, k_min));
        },
        "n"_a, "edges"_a, "k_min"_a,
        "Sorted column indices (lexicographic ranks) of the 4-subsets with at least k_min >= 3 of the edges.");
  m.def("quad_signs",
        [](Points pts, Quads quads) {
          const int n = checked_n(pts);
          std::vector<int8_t> s;
          {
            nb::gil_scoped_release release;
            s = mintet::quad_signs(n, pts.data(), quads.data(), quads.shape(0));
          }
          return to_numpy(std::move(s));
        },
        "points"_a, "quads"_a, "Exact signs of det[b - a, c - a, d - a] for the rows (a, b, c, d) of quads.");
}

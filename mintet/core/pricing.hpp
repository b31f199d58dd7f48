// Exact pricing of the tetrahedralization LP: reduced costs of every 4-subset for a dual.
//
// Columns are the 4-subsets a < b < c < d of range(n) in lexicographic order
// (their rank is the column index); rows are the triangles a < b < c, also
// ranked lexicographically.  For a dual W / one (W: integer numerators by
// triangle rank, the cell rows of polygonal facets already folded onto their
// triangles, `one` the common denominator) the reduced cost of a column is
//
//   D = one - s * (W[abc] - W[abd] + W[acd] - W[bcd]),  s = orient(a, b, c, d),
//
// times `one`, computed exactly in 128-bit integers; coplanar 4-subsets
// (s = 0) are no columns.  The orientation is computed on the fly (float
// filter, exact fallback), so no table of C(n, 4) signs is held.
//
// Pruning (sound): with M_uw = max |W[uwx]| over x > w (the triangles that extend the edge
// u < w past w) and M_u = max |W[uxy]| over u < x < y (the triangles whose first vertex is u),
// every d > c has |W[abd]| <= M_ab, |W[acd]| <= M_ac, |W[bcd]| <= M_bc, and also
// |W[abc]| <= M_ab, |W[acd]| <= M_a, |W[bcd]| <= M_b, so
//   |W[abc] - W[abd] + W[acd] - W[bcd]| <= |W[abc]| + M_ab + M_ac + M_bc
//                                        <= M_ab + M_ab + M_a + M_b,
// and D >= one - (that bound) for every d.  When this lower bound exceeds the
// largest threshold asked for (D < 0 for the bound term, D < -tol for the
// candidates, D <= threshold for the selection), no column of the triangle
// abc (resp. of the pair ab) can be reported or add to the negative sum, and
// its signs are never computed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace mintet {

// Lexicographic ranks of the sorted triples and quadruples of range(n).
struct Ranks {
  int n = 0;
  std::vector<int64_t> t3;  // t3[x]: triples whose first element is < x (x = 0..n)
  std::vector<int64_t> t4;  // t4[x]: quadruples whose first element is < x
  std::vector<int64_t> p2;  // p2[x]: pairs whose first element is < x
  explicit Ranks(int n);
  int64_t triples() const { return t3[size_t(n)]; }
  int64_t quads() const { return t4[size_t(n)]; }
  int64_t triple(int a, int b, int c) const { return t3[size_t(a)] + p2[size_t(b)] - p2[size_t(a) + 1] + (c - b - 1); }
  int64_t quad(int a, int b, int c, int d) const { return t4[size_t(a)] + triple(b, c, d) - t3[size_t(a) + 1]; }
};

// The duals of a scan are combinations of a few dense tables W_0, W_1, ... (numerators by
// triangle rank, |W| <= 2^60): dual j is p0 W[base0] + p1 W[base1] (base1 = -1: p0 W[base0]
// alone), so the scalings of a master's dual and the points between it and the stability
// centre all read two tables, not one each.  The caller keeps |p0| max|W[base0]| +
// |p1| max|W[base1]| <= 2^60, so every v and D below fits in 64 bits.
struct DualSpec {
  int base0 = 0, base1 = -1;
  int64_t p0 = 1, p1 = 0;
  int64_t one = 1;            // D = one - s * v
  int64_t k_best = 0;         // report the k most negative columns with D < -tol not in `present`
  int64_t tol = 0;
};

// A scan evaluates several duals at once: the signs (the costly part) are computed once per
// 4-subset, the alternating sums v once per table.
struct PricingQuery {
  std::vector<const int64_t*> tables;  // dense by triangle rank, C(n, 3) entries each
  std::vector<DualSpec> duals;
  const int64_t* present = nullptr;  // sorted column indices already in the master
  size_t n_present = 0;
  bool want_below = false;    // report every column with D <= threshold for the first dual
  int64_t threshold = 0;
  bool prune = true;
  int threads = 1;
  int first_lo = 0, first_hi = -1;  // scan the columns whose first vertex is in [first_lo, first_hi)
};

struct DualResult {
  __int128 neg_total = 0;     // sum of the negative D
  std::vector<std::pair<int64_t, int64_t>> best;  // (D, column), most negative first, ties by column
};

struct PricingResult {
  std::vector<DualResult> duals;
  int64_t columns = 0;        // non-degenerate 4-subsets whose sign was computed
  int64_t pruned = 0;         // 4-subsets skipped by the bounds (for every dual at once)
  std::vector<int64_t> below;  // sorted columns with D <= threshold (first dual)
};

// The pruning bounds of a query's tables: per table, M_uw (Me, n*n, row-major u < w) and M_u
// (Mv) as defined above; dual j's bounds are |p0| M[base0] + |p1| M[base1].  They depend on the duals only, so a
// scan split into blocks builds them once and shares them (see price).
struct PruneTables {
  std::vector<std::vector<int64_t>> Me, Mv;
};
PruneTables prune_tables(int n, const PricingQuery& q);

// The scan of q's columns; with q.prune, `tables` (prune_tables of the same n and duals) saves
// building them again, and nullptr builds them here.
PricingResult price(int n, const double* xyz, const PricingQuery& q, const PruneTables* tables = nullptr);

// Sorted column indices of the 4-subsets with at least k_min >= 3 hull edges
// (edges given as pairs u, w).
std::vector<int64_t> rich_columns(int n, const std::vector<std::pair<int, int>>& edges, int k_min);

// Exact orientation signs of given 4-subsets (rows of 4 indices).
std::vector<int8_t> quad_signs(int n, const double* xyz, const int64_t* quads, size_t count);

}  // namespace mintet

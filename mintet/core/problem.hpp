// One point set in convex position and what every tetrahedralization of it shares:
// coordinates, the hull's edges / diagonals / facet triangles, and the memo of
// exactly computed orientation signs.
#pragma once

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "flatmap.hpp"
#include "predicates.hpp"

namespace mintet {

// A corner of a polygonal facet (four or more corners): which facet, and where on it.
struct PolyCorner {
  int polygon;  // index into Problem::polys
  int pos;      // its position in that facet's cyclic order
};

class Problem {
 public:
  // xyz: 3n doubles; hull_edges: codes u*n+w (u < w) of every segment between
  // two corners of one facet; diagonals: those that are not polygon sides;
  // polygons: facets as cyclic corner lists; degenerate: track 2-2 / 4-4 flips.
  Problem(std::vector<double> xyz, const std::vector<uint64_t>& hull_edges,
          const std::vector<uint64_t>& diagonals, const std::vector<std::vector<int>>& polygons,
          bool degenerate);

  int n;
  std::vector<double> xyz;
  FlatSet hull_edges;
  FlatSet diagonals;
  bool degenerate;
  // Polygonal facets (four or more corners) in cyclic order, and each vertex's
  // corners of them (vertex v's are corners[corner_start[v] .. corner_start[v + 1]]).
  // Linear in the facets' sizes: a facet's C(k, 3) triangles are never listed.
  std::vector<std::vector<int>> polys;
  std::vector<int> corner_start;
  std::vector<PolyCorner> corners;

  const double* p(int i) const { return &xyz[3 * size_t(i)]; }
  uint64_t face_code(int a, int b, int c) const { return (uint64_t(a) * n + b) * n + c; }  // a < b < c
  uint64_t edge_code(int a, int b) const { return a < b ? uint64_t(a) * n + b : uint64_t(b) * n + a; }
  bool is_hull_edge(uint64_t ec) const { return hull_edges.contains(ec); }
  // The polygonal facet holding corners a, b and c, and their positions on it; -1 if none.
  int facet_of(int a, int b, int c, int pos[3]) const;
  int position_on(int v, int polygon) const;  // v's position on that facet, -1 if v is not its corner

  // Exact orientation sign of four point indices (filter, then the memoised exact value).
  int orient(int a, int b, int c, int d) const {
    // A static filter first (one bound for the whole point set), then the
    // per-quadruple filter, then exact arithmetic.  A static bound of 0 means
    // the set's extents under- or overflow the analysis: it certifies nothing.
    if (static_bound_ > 0.0) {
      const double det = orient_det(p(a), p(b), p(c), p(d));
      if (det > static_bound_) return -1;
      if (-det > static_bound_) return 1;
    }
    int s = orient_filtered(p(a), p(b), p(c), p(d));
    return s != 0 ? s : orient_slow(a, b, c, d);
  }
  // Does segment de cross the interior of triangle abc? (the legality of 2-3 and 3-2 flips)
  bool crosses(int a, int b, int c, int d, int e) const;

  // Are some four of the points coplanar?  (All C(n, 4) quadruples, exactly.)
  bool has_coplanar_quadruple() const;

  uint64_t exact_calls() const { return exact_calls_; }
  size_t memo_size() const { return memo_.size(); }

 private:
  int orient_slow(int a, int b, int c, int d) const;
  struct QuadHash {
    size_t operator()(const std::array<int, 4>& q) const;
  };
  // Signs the filter could not certify, by sorted quadruple: exact arithmetic is
  // slow and degenerate solids ask for the same coplanar quadruples again and again.
  mutable std::unordered_map<std::array<int, 4>, int8_t, QuadHash> memo_;
  mutable uint64_t exact_calls_ = 0;
  double static_bound_ = 0.0;
};

}  // namespace mintet

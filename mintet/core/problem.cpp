#include "problem.hpp"

#include <algorithm>
#include <stdexcept>

namespace mintet {

Problem::Problem(std::vector<double> xyz_, const std::vector<uint64_t>& hull_edges_,
                 const std::vector<uint64_t>& diagonals_, const std::vector<std::vector<int>>& polygons,
                 bool degenerate_)
    : n(int(xyz_.size() / 3)),
      xyz(std::move(xyz_)),
      hull_edges(hull_edges_.size()),
      diagonals(diagonals_.size()),
      degenerate(degenerate_) {
  if (xyz.size() % 3 != 0 || n < 4) throw std::invalid_argument("points must be an (n, 3) array with n >= 4");
  // Codes of triangles need n^3 < 2^64.
  if (n > 2000000) throw std::invalid_argument("at most 2,000,000 points");
  {
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) lo[k] = hi[k] = xyz[size_t(k)];
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], xyz[3 * size_t(i) + k]);
        hi[k] = std::max(hi[k], xyz[3 * size_t(i) + k]);
      }
    static_bound_ = static_orient_bound(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  }
  for (uint64_t e : hull_edges_)
    if (!hull_edges.contains(e)) hull_edges.insert(e, Empty{});
  for (uint64_t e : diagonals_)
    if (!diagonals.contains(e)) diagonals.insert(e, Empty{});
  std::vector<int> count(size_t(n) + 1, 0);
  for (const auto& poly : polygons) {
    if (poly.size() < 4) continue;
    for (int v : poly) {
      if (v < 0 || v >= n) throw std::invalid_argument("a polygon corner is not a point index");
      ++count[size_t(v) + 1];
    }
    polys.push_back(poly);
  }
  corner_start.assign(size_t(n) + 1, 0);
  for (int v = 0; v < n; ++v) corner_start[size_t(v) + 1] = corner_start[size_t(v)] + count[size_t(v) + 1];
  corners.resize(size_t(corner_start[size_t(n)]));
  std::vector<int> fill(corner_start.begin(), corner_start.end() - 1);
  for (int id = 0; id < int(polys.size()); ++id)
    for (int i = 0; i < int(polys[size_t(id)].size()); ++i)
      corners[size_t(fill[size_t(polys[size_t(id)][size_t(i)])]++)] = PolyCorner{id, i};
}

int Problem::position_on(int v, int polygon) const {
  for (int i = corner_start[size_t(v)]; i < corner_start[size_t(v) + 1]; ++i)
    if (corners[size_t(i)].polygon == polygon) return corners[size_t(i)].pos;
  return -1;
}

int Problem::facet_of(int a, int b, int c, int pos[3]) const {
  if (polys.empty()) return -1;
  // Two facets share at most an edge, so the facet of three corners is unique.
  for (int i = corner_start[size_t(a)]; i < corner_start[size_t(a) + 1]; ++i) {
    const int id = corners[size_t(i)].polygon;
    const int pb = position_on(b, id);
    if (pb < 0) continue;
    const int pc = position_on(c, id);
    if (pc < 0) continue;
    pos[0] = corners[size_t(i)].pos;
    pos[1] = pb;
    pos[2] = pc;
    return id;
  }
  return -1;
}

size_t Problem::QuadHash::operator()(const std::array<int, 4>& q) const {
  uint64_t h = 0x9E3779B97F4A7C15ull;
  for (int v : q) h = (h ^ uint64_t(uint32_t(v))) * 0xBF58476D1CE4E5B9ull;
  return size_t(h ^ (h >> 31));
}

int Problem::orient_slow(int a, int b, int c, int d) const {
  // Sort the quadruple, counting transpositions: the sign flips with each.
  std::array<int, 4> q = {a, b, c, d};
  int parity = 1;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j + 1 < 4 - i; ++j)
      if (q[j] > q[j + 1]) {
        std::swap(q[j], q[j + 1]);
        parity = -parity;
      }
  if (q[0] == q[1] || q[1] == q[2] || q[2] == q[3]) return 0;
  auto it = memo_.find(q);
  int s;
  if (it != memo_.end()) {
    s = it->second;
  } else {
    s = orient_exact(p(q[0]), p(q[1]), p(q[2]), p(q[3]));
    ++exact_calls_;
    memo_.emplace(q, int8_t(s));
  }
  return s * parity;
}

bool Problem::has_coplanar_quadruple() const {
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c)
        for (int d = c + 1; d < n; ++d)
          if (orient(a, b, c, d) == 0) return true;
  return false;
}

bool Problem::crosses(int a, int b, int c, int d, int e) const {
  if (orient(a, b, c, d) * orient(a, b, c, e) >= 0) return false;
  int t = orient(d, e, a, b);
  return t != 0 && orient(d, e, b, c) == t && orient(d, e, c, a) == t;
}

}  // namespace mintet

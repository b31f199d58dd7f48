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
  for (const auto& poly : polygons) {
    if (poly.size() < 4) continue;
    int id = int(poly_tris.size());
    poly_tris.emplace_back();
    auto& tris = poly_tris.back();
    std::vector<int> corners(poly.begin(), poly.end());
    std::sort(corners.begin(), corners.end());
    auto pos = [&](int v) { return int(std::find(poly.begin(), poly.end(), v) - poly.begin()); };
    const int k = int(corners.size());
    for (int i = 0; i < k; ++i)
      for (int j = i + 1; j < k; ++j)
        for (int l = j + 1; l < k; ++l) {
          std::array<int, 3> ps = {pos(corners[i]), pos(corners[j]), pos(corners[l])};
          std::sort(ps.begin(), ps.end());
          uint64_t code = face_code(corners[i], corners[j], corners[l]);
          tris.emplace_back(code, ps);
          facet_tris.insert(code, FacetTri{ps, id});
        }
  }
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

#include "initial.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace mintet {

namespace {

constexpr double kEps = 1.1102230246251565e-16;  // 2^-53

// A live hull facet (outward: the other points are on its negative side) with
// its float plane n . x = off and the magnitudes that bound the plane's rounding.
struct Facet {
  int v[3];
  double nrm[3], absn[3], off, absoff;
  bool alive;
};

Facet make_facet(const Problem& P, int a, int b, int c) {
  const double *A = P.p(a), *B = P.p(b), *C = P.p(c);
  const double vx = B[0] - A[0], vy = B[1] - A[1], vz = B[2] - A[2];
  const double wx = C[0] - A[0], wy = C[1] - A[1], wz = C[2] - A[2];
  Facet f;
  f.v[0] = a;
  f.v[1] = b;
  f.v[2] = c;
  f.nrm[0] = vy * wz - vz * wy;
  f.nrm[1] = vz * wx - vx * wz;
  f.nrm[2] = vx * wy - vy * wx;
  f.absn[0] = std::fabs(vy * wz) + std::fabs(vz * wy);
  f.absn[1] = std::fabs(vz * wx) + std::fabs(vx * wz);
  f.absn[2] = std::fabs(vx * wy) + std::fabs(vy * wx);
  f.off = f.nrm[0] * A[0] + f.nrm[1] * A[1] + f.nrm[2] * A[2];
  f.absoff = f.absn[0] * std::fabs(A[0]) + f.absn[1] * std::fabs(A[1]) + f.absn[2] * std::fabs(A[2]);
  f.alive = true;
  return f;
}

// Does point q see facet f strictly (q on the positive side of its plane)?  The
// float plane decides when it is farther from zero than the first-order error
// bound of mintet.hull (64 eps (|n| |q| + |off|), six times what the evaluation
// needs; 1e-300 covers underflow); otherwise the exact orientation decides.
bool sees(const Problem& P, const Facet& f, int q) {
  const double* Q = P.p(q);
  const double val = f.nrm[0] * Q[0] + f.nrm[1] * Q[1] + f.nrm[2] * Q[2] - f.off;
  const double bound =
      64.0 * kEps * (f.absn[0] * std::fabs(Q[0]) + f.absn[1] * std::fabs(Q[1]) + f.absn[2] * std::fabs(Q[2]) + f.absoff) +
      1e-300;
  if (val > bound) return true;
  if (val < -bound) return false;
  return P.orient(f.v[0], f.v[1], f.v[2], q) > 0;
}

}  // namespace

std::vector<Tet> placing(const Problem& P, const std::vector<int>& order) {
  const int n = P.n;
  if (int(order.size()) != n) throw std::invalid_argument("the order must list every point once");
  {
    std::vector<char> seen(size_t(n), 0);
    for (int v : order) {
      if (v < 0 || v >= n || seen[size_t(v)]) throw std::invalid_argument("the order must list every point once");
      seen[size_t(v)] = 1;
    }
  }
  const int a = order[0], b = order[1], c = order[2];
  size_t j = 3;
  while (j < order.size() && P.orient(a, b, c, order[j]) == 0) ++j;
  if (j == order.size()) throw std::invalid_argument("all points are coplanar");
  const int d = order[j];
  std::vector<int> rest(order.begin() + 3, order.end());
  rest.erase(rest.begin() + long(j - 3));

  std::vector<Facet> F;
  FlatMap<int> edge(4 * size_t(n));  // directed edge u -> w of a live facet: its index
  auto add = [&](int x, int y, int z) {
    int id = int(F.size());
    F.push_back(make_facet(P, x, y, z));
    const int v[3] = {x, y, z};
    for (int k = 0; k < 3; ++k) {
      uint64_t key = uint64_t(v[k]) * uint64_t(n) + uint64_t(v[(k + 1) % 3]);
      if (int* r = edge.find_mut(key))
        *r = id;
      else
        edge.insert(key, id);
    }
  };
  const int start[4][4] = {{a, b, c, d}, {a, b, d, c}, {a, c, d, b}, {b, c, d, a}};
  for (const auto& t : start) {
    int x = t[0], y = t[1], z = t[2];
    if (P.orient(x, y, z, t[3]) > 0) std::swap(y, z);
    add(x, y, z);
  }
  std::vector<Tet> tets{sort4(a, b, c, d)};
  std::vector<int> vis, live;
  std::vector<std::pair<int, int>> horizon;
  std::vector<char> visible_mark;
  for (int p : rest) {
    vis.clear();
    for (int i = 0; i < int(F.size()); ++i)
      if (F[size_t(i)].alive && sees(P, F[size_t(i)], p)) vis.push_back(i);
    if (vis.empty())
      throw std::invalid_argument("point " + std::to_string(p) +
                                  " is not a vertex of the hull (it lies inside or on the hull of the others)");
    visible_mark.assign(F.size(), 0);
    for (int i : vis) visible_mark[size_t(i)] = 1;
    horizon.clear();
    for (int i : vis) {
      const Facet& f = F[size_t(i)];
      tets.push_back(sort4(f.v[0], f.v[1], f.v[2], p));
      for (int k = 0; k < 3; ++k) {
        int u = f.v[k], w = f.v[(k + 1) % 3];
        const int* across = edge.find(uint64_t(w) * uint64_t(n) + uint64_t(u));
        if (!across || !visible_mark[size_t(*across)]) horizon.emplace_back(u, w);
      }
    }
    for (int i : vis) F[size_t(i)].alive = false;
    for (const auto& [u, w] : horizon) add(u, w, p);
    // Drop dead facets now and then, so the visibility scan stays over live ones.
    if (F.size() > 2 * size_t(2 * n) + 64) {
      std::vector<Facet> keep;
      for (const Facet& f : F)
        if (f.alive) keep.push_back(f);
      F.swap(keep);
      edge.reset(4 * size_t(n));
      for (int i = 0; i < int(F.size()); ++i)
        for (int k = 0; k < 3; ++k) {
          uint64_t key = uint64_t(F[size_t(i)].v[k]) * uint64_t(n) + uint64_t(F[size_t(i)].v[(k + 1) % 3]);
          edge.insert(key, i);
        }
    }
  }
  return tets;
}

}  // namespace mintet

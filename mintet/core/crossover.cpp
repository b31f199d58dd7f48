#include "crossover.hpp"

#include <algorithm>
#include <stdexcept>

namespace mintet {

namespace {

// A set of tets of one tetrahedralization: a tet is its smallest face plus an
// apex, and a face has at most two apexes there, so the set is exact for any n.
class TetSet {
 public:
  explicit TetSet(const Problem& p) : P(p) {}
  bool contains(const Tet& t) const {
    const auto* r = map_.find(P.face_code(t[0], t[1], t[2]));
    return r && ((*r)[0] == t[3] || (*r)[1] == t[3]);
  }
  void insert(const Tet& t) {
    uint64_t code = P.face_code(t[0], t[1], t[2]);
    if (auto* r = map_.find_mut(code))
      (*r)[1] = t[3];
    else
      map_.insert(code, {t[3], -1});
    items.push_back(t);
  }
  std::vector<Tet> items;

 private:
  const Problem& P;
  FlatMap<std::array<int32_t, 2>> map_;
};

inline Tet with_apex(int x, int y, int z, int w) {  // x < y < z
  if (w < y) return w < x ? Tet{w, x, y, z} : Tet{x, w, y, z};
  return w < z ? Tet{x, y, w, z} : Tet{x, y, z, w};
}

// Facets of up to this many corners are searched by looking up each of their C(k, 3)
// triangles in the other parent (at most 120 lookups); larger ones by the walk.
constexpr int kListCorners = 10;

// The other parent's tets on triangles of fc's polygonal facet that overlap fc, in
// the order of their triangles' codes.  Corners of a convex polygon: two corner
// triangles (or a chord and a triangle) have disjoint interiors iff one's corners
// lie on a single closed arc between two corners of the other.  On a large facet
// the other parent's triangles that overlap fc are found by a walk, never by
// listing the facet's C(k, 3) triangles: first around fc's corner i (a fan that
// covers fc's angle there), then from triangle to triangle across the chords that
// meet fc's interior (they cover fc, and no corner lies inside it, so the walk
// reaches every one).
void facet_overlaps(const Problem& P, uint64_t fc, const Tetra& other, std::vector<Tet>& out) {
  const uint64_t n = uint64_t(P.n);
  int pos[3];
  const int id = P.facet_of(int(fc / (n * n)), int((fc / n) % n), int(fc % n), pos);
  if (id < 0) return;
  const std::vector<int>& C = P.polys[size_t(id)];
  const int K = int(C.size());
  std::sort(pos, pos + 3);
  const int i = pos[0], j = pos[1], k = pos[2];
  auto arc = [&](int v, int which) {  // v on the closed arc [i, j], [j, k] or [k, i]
    return which == 0 ? (i <= v && v <= j) : which == 1 ? (j <= v && v <= k) : (v >= k || v <= i);
  };
  auto outside = [&](std::initializer_list<int> vs) {
    for (int which = 0; which < 3; ++which) {
      bool all = true;
      for (int v : vs) all = all && arc(v, which);
      if (all) return true;
    }
    return false;
  };
  auto code = [&](int a, int b, int c) {
    int x = C[size_t(a)], y = C[size_t(b)], z = C[size_t(c)];
    if (x > y) std::swap(x, y);
    if (y > z) std::swap(y, z);
    if (x > y) std::swap(x, y);
    return P.face_code(x, y, z);
  };
  static thread_local std::vector<std::pair<uint64_t, Tet>> found;
  found.clear();
  auto emit = [&](uint64_t tc, const FaceRec* f) {
    found.emplace_back(tc, with_apex(int(tc / (n * n)), int((tc / n) % n), int(tc % n), f->a0));
  };
  auto flush = [&] {
    std::sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (const auto& [c, tet] : found) out.push_back(tet);
  };
  if (K <= kListCorners) {
    for (int a = 0; a < K; ++a)
      for (int b = a + 1; b < K; ++b)
        for (int c = b + 1; c < K; ++c) {
          if (outside({a, b, c})) continue;
          const uint64_t tc = code(a, b, c);
          if (const FaceRec* f = other.faces.find(tc)) emit(tc, f);
        }
    flush();
    return;
  }
  // The third corner (a position) of the other triangle of this facet on chord ab,
  // across from corner c: the far end of the chord's link, a path from C[c].
  static thread_local std::vector<int> path;
  if (path.size() < size_t(P.n)) path.resize(size_t(P.n));
  auto across = [&](int a, int b, int c) {
    const int len = other.link(C[size_t(a)], C[size_t(b)], C[size_t(c)], path.data(), P.n);
    if (len < 2 || path[0] != C[size_t(c)]) throw std::logic_error("a facet chord's link is not a path from its triangle");
    const int w = P.position_on(path[size_t(len - 1)], id);
    if (w < 0) throw std::logic_error("a facet chord's other triangle leaves the facet");
    return w;
  };
  // The fan at corner i, from the side (i, i + 1): its first triangle by lookups.
  const int s = (i + 1) % K;
  int b = -1;
  for (int t = (i + 2) % K; t != i; t = (t + 1) % K)
    if (other.faces.find(code(i, s, t))) {
      b = t;
      break;
    }
  if (b < 0) throw std::logic_error("the other parent has no triangle on a facet side");
  int a = s;  // the fan triangle (i, a, b), positions counted from i
  auto rel = [&](int v) { return (v - i + K) % K; };
  while (outside({i, a, b})) {
    if (rel(b) >= rel(k)) throw std::logic_error("the fan at a facet corner misses the triangle's angle");
    const int w = across(i, b, a);
    a = b;
    b = w;
  }
  static thread_local std::vector<std::array<int, 3>> todo;
  static thread_local std::vector<uint64_t> seen;
  todo.assign(1, {i, a, b});
  seen.assign(1, code(i, a, b));
  while (!todo.empty()) {
    const std::array<int, 3> t = todo.back();
    todo.pop_back();
    const uint64_t tc = code(t[0], t[1], t[2]);
    emit(tc, other.faces.find(tc));
    for (int e = 0; e < 3; ++e) {
      const int u = t[size_t(e)], v = t[size_t((e + 1) % 3)], opp = t[size_t((e + 2) % 3)];
      if (outside({u, v})) continue;  // a chord off fc's interior (a facet side always is: it has no far side)
      const int w = across(u, v, opp);
      const uint64_t wc = code(u, v, w);
      if (std::find(seen.begin(), seen.end(), wc) != seen.end()) continue;
      seen.push_back(wc);
      todo.push_back({u, v, w});
    }
  }
  flush();
}

}  // namespace

Region component(const Tetra& t1, const Tetra& t2, const std::vector<Tet>& seeds, int limit) {
  const Problem& P = *t1.P;
  const Tetra* parent[2] = {&t1, &t2};
  TetSet C[2] = {TetSet(P), TetSet(P)};
  std::vector<std::pair<int, Tet>> queue;
  std::vector<Tet> sorted_seeds(seeds);
  std::sort(sorted_seeds.begin(), sorted_seeds.end());
  for (const Tet& s : sorted_seeds)
    if (!C[0].contains(s)) {
      C[0].insert(s);
      queue.emplace_back(0, s);
    }
  std::vector<Tet> overlaps;
  Region out;
  for (size_t head = 0; head < queue.size(); ++head) {
    const int side = queue[head].first;
    const Tet s = queue[head].second;
    const Tetra& own = *parent[side];
    const Tetra& other = *parent[1 - side];
    const int fx[4][4] = {{s[0], s[1], s[2], s[3]}, {s[0], s[1], s[3], s[2]}, {s[0], s[2], s[3], s[1]}, {s[1], s[2], s[3], s[0]}};
    for (const auto& f : fx) {
      const int x = f[0], y = f[1], z = f[2], apex = f[3];
      const uint64_t fc = P.face_code(x, y, z);
      int w, into;
      if (const FaceRec* ap = other.faces.find(fc)) {
        // (a) The other parent's tet on s's side of the face overlaps s.
        if (ap->a1 < 0) {
          w = ap->a0;  // a boundary face there: its tet is inside, on s's side
        } else {
          int sg = P.orient(x, y, z, apex);
          w = P.orient(x, y, z, ap->a0) == sg ? ap->a0 : ap->a1;
        }
        into = 1 - side;
      } else {
        const FaceRec* mine = own.faces.find(fc);
        if (mine->a1 < 0) {
          // (c) A facet triangle the other parent does not use.
          overlaps.clear();
          facet_overlaps(P, fc, other, overlaps);
          for (const Tet& t : overlaps)
            if (!C[1 - side].contains(t)) {
              C[1 - side].insert(t);
              queue.emplace_back(1 - side, t);
            }
          continue;
        }
        // (b) An interior face the other parent lacks is not on the common boundary.
        w = mine->a0 == apex ? mine->a1 : mine->a0;
        into = side;
      }
      Tet t = with_apex(x, y, z, w);
      if (!C[into].contains(t)) {
        C[into].insert(t);
        queue.emplace_back(into, t);
      }
    }
    if (limit >= 0 && int(C[0].items.size() + C[1].items.size()) > limit) {
      out.too_large = true;
      return out;
    }
  }
  out.c1 = std::move(C[0].items);
  out.c2 = std::move(C[1].items);
  return out;
}

namespace {

std::shared_ptr<Tetra> swapped(const Tetra& t, const std::vector<Tet>& out, const std::vector<Tet>& into, Cloner clone,
                               void* ctx) {
  auto child = clone(t, ctx);
  std::vector<Tet> o(out), i(into);
  std::sort(o.begin(), o.end());
  std::sort(i.begin(), i.end());
  child->replace(o, i);
  return child;
}

// Internal edges of a absent from b, sorted.
std::vector<uint64_t> edges_missing(const Tetra& a, const Tetra& b) {
  std::vector<uint64_t> out;
  a.edges.each_unshared(b.edges, [&](uint64_t key, const EdgeRec&) {
    if (!b.edges.contains(key) && !a.P->is_hull_edge(key)) out.push_back(key);
  });
  std::sort(out.begin(), out.end());
  return out;
}

// The tets of t around its internal edge ec, from its link walked in cyclic order.
std::vector<Tet> tets_around(const Tetra& t, uint64_t ec) {
  const int n = t.n(), d = int(ec / uint64_t(n)), e = int(ec % uint64_t(n));
  const int k = t.edges.find(ec)->count;
  std::vector<int> ring(static_cast<size_t>(k));
  if (t.link(d, e, t.link_vertex(ec), ring.data(), k) != k)
    throw std::logic_error("an edge's link walk disagrees with its face count");
  std::vector<Tet> out;
  out.reserve(size_t(k));
  for (int i = 0; i < k; ++i) out.push_back(sort4(d, e, ring[size_t(i)], ring[size_t((i + 1) % k)]));
  return out;
}

// How many tets of a are absent from b (one pass over a's faces: a tet is apex w > c of its face abc).
size_t tets_missing(const Tetra& a, const Tetra& b) {
  const uint64_t n = uint64_t(a.n());
  size_t diff = 0;
  a.faces.each_unshared(b.faces, [&](uint64_t key, const FaceRec& f) {
    const int x = int(key / (n * n)), y = int((key / n) % n), z = int(key % n);
    for (int w : {f.a0, f.a1})
      if (w > z && !b.has_tet(Tet{x, y, z, w})) ++diff;
  });
  return diff;
}

}  // namespace

std::shared_ptr<Tetra> plain_clone(const Tetra& t, void*) { return std::make_shared<Tetra>(t); }

Crossed crossover(const std::shared_ptr<const Tetra>& t1, const std::shared_ptr<const Tetra>& t2, Rng& rng, int limit,
                  Cloner clone, void* ctx) {
  const Crossed copies{nullptr, nullptr, false};
  const Tetra* first = t1.get();
  const Tetra* second = t2.get();
  std::vector<uint64_t> cand = edges_missing(*first, *second);
  if (cand.empty()) {
    std::swap(first, second);
    cand = edges_missing(*first, *second);
  }
  if (cand.empty()) return copies;
  const uint64_t ec = cand[size_t(rng.below(int64_t(cand.size())))];
  // Second lacks the edge, so it has none of first's tets around it: those are the seeds.
  std::vector<Tet> seeds = tets_around(*first, ec);
  Region r = component(*first, *second, seeds, limit);
  if (r.too_large) return copies;
  // The whole difference would just exchange the parents, and then first with c1 swapped
  // for c2 is second, fingerprint and all: unequal fingerprints rule it out exactly, and
  // equal ones are confirmed by counting the difference.
  uint64_t key = first->zkey;
  for (const Tet& t : r.c1) key ^= tet_hash(first->n(), t);
  for (const Tet& t : r.c2) key ^= tet_hash(first->n(), t);
  if (key == second->zkey && r.c1.size() == tets_missing(*first, *second)) return copies;
  // Valid by construction on any input (see component): no verify needed.
  auto a = swapped(*first, r.c1, r.c2, clone, ctx);
  auto b = swapped(*second, r.c2, r.c1, clone, ctx);
  if (first == t2.get()) std::swap(a, b);
  return Crossed{a, b, true};
}

}  // namespace mintet

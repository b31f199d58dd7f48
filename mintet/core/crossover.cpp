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

// The other parent's tets on triangles of fc's polygonal facet that overlap fc
// (corners of a convex polygon: two corner triangles have disjoint interiors iff
// one's corners lie on a single closed arc between two corners of the other).
void facet_overlaps(const Problem& P, uint64_t fc, const Tetra& other, std::vector<Tet>& out) {
  const FacetTri* ft = P.facet_tris.find(fc);
  if (!ft) return;
  const int i = ft->pos[0], j = ft->pos[1], k = ft->pos[2];
  const uint64_t n = uint64_t(P.n);
  for (const auto& [code, q] : P.poly_tris[size_t(ft->polygon)]) {
    const FaceRec* f = other.faces.find(code);
    if (!f) continue;
    auto all = [&](auto pred) { return pred(q[0]) && pred(q[1]) && pred(q[2]); };
    if (all([&](int v) { return i <= v && v <= j; }) || all([&](int v) { return j <= v && v <= k; }) ||
        all([&](int v) { return v >= k || v <= i; }))
      continue;
    out.push_back(with_apex(int(code / (n * n)), int((code / n) % n), int(code % n), f->a0));
  }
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

#include "tetra.hpp"

#include <algorithm>
#include <stdexcept>

namespace mintet {

namespace {

// Tables smaller than this (slots) stay in the caches; prefetching them only costs.
constexpr size_t kPrefetchFrom = 1 << 14;

uint64_t splitmix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline void sort3(int& a, int& b, int& c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
}

// The four faces of a sorted tet, each with the apex opposite it.
struct FaceOf {
  int x, y, z, apex;
};
inline void faces_of(const Tet& t, FaceOf out[4]) {
  out[0] = {t[0], t[1], t[2], t[3]};
  out[1] = {t[0], t[1], t[3], t[2]};
  out[2] = {t[0], t[2], t[3], t[1]};
  out[3] = {t[1], t[2], t[3], t[0]};
}

constexpr int kEdgeOf[6][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2}, {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}};

}  // namespace

Tet sort4(int a, int b, int c, int d) {
  // A sorting network (five compare-exchanges).
  if (a > b) std::swap(a, b);
  if (c > d) std::swap(c, d);
  if (a > c) std::swap(a, c);
  if (b > d) std::swap(b, d);
  if (b > c) std::swap(b, c);
  return {a, b, c, d};
}

uint64_t tet_hash(int n, const Tet& t) {
  // A bijective mix of the tet's code (wrapping for n > 65535): an XOR of these
  // over two different tet sets is equal only by accident.
  const uint64_t m = uint64_t(n);
  return splitmix(((uint64_t(t[0]) * m + t[1]) * m + t[2]) * m + t[3]);
}

uint64_t five_key(int n, int a, int b, int c, int d, int e) {
  // Sorted once (a network of nine min/max, no branches to mispredict), each of the
  // five tets is the sorted five less one point.
  int v[5] = {a, b, c, d, e};
  auto cx = [&](int i, int j) {
    const int lo = std::min(v[i], v[j]), hi = std::max(v[i], v[j]);
    v[i] = lo;
    v[j] = hi;
  };
  cx(0, 1), cx(3, 4), cx(2, 4), cx(2, 3), cx(0, 3), cx(0, 2), cx(1, 4), cx(1, 3), cx(1, 2);
  return tet_hash(n, {v[1], v[2], v[3], v[4]}) ^ tet_hash(n, {v[0], v[2], v[3], v[4]}) ^
         tet_hash(n, {v[0], v[1], v[3], v[4]}) ^ tet_hash(n, {v[0], v[1], v[2], v[4]}) ^
         tet_hash(n, {v[0], v[1], v[2], v[3]});
}

Tetra::Tetra(std::shared_ptr<const Problem> problem, std::vector<Tet> tets)
    : P(std::move(problem)),
      // A tetrahedralization with t tets has 2t + n - 2 faces and t + 2n - 3 edges (Euler).
      faces(2 * tets.size() + size_t(P->n)),
      edges(tets.size() + 2 * size_t(P->n)),
      degree(P->n, 0) {
  const int n = P->n;
  for (Tet& t : tets) {
    for (int v : t)
      if (v < 0 || v >= n) throw std::invalid_argument("a tet refers to a point index outside 0..n-1");
    std::sort(t.begin(), t.end());
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[3]) throw std::invalid_argument("a tet repeats a vertex");
  }
  std::sort(tets.begin(), tets.end());
  if (std::adjacent_find(tets.begin(), tets.end()) != tets.end())
    throw std::invalid_argument("a tet is listed twice");
  for (const Tet& t : tets) {
    FaceOf fs[4];
    faces_of(t, fs);
    for (const FaceOf& f : fs) {
      const FaceRec* r = faces.find(P->face_code(f.x, f.y, f.z));
      if (r && r->a1 >= 0) throw std::invalid_argument("a face is shared by more than two tets");
    }
    add_tet(t);
  }
  build_candidates();
}

std::vector<Tet> Tetra::tets() const {
  std::vector<Tet> out;
  out.reserve(size_t(ntets));
  const uint64_t n = uint64_t(P->n);
  faces.each([&](uint64_t key, const FaceRec& f) {
    int a = int(key / (n * n)), b = int((key / n) % n), c = int(key % n);
    if (f.a0 > c) out.push_back({a, b, c, f.a0});
    if (f.a1 > c) out.push_back({a, b, c, f.a1});
  });
  std::sort(out.begin(), out.end());
  return out;
}

bool Tetra::has_tet(const Tet& t) const {
  const FaceRec* f = faces.find(P->face_code(t[0], t[1], t[2]));
  return f && (f->a0 == t[3] || f->a1 == t[3]);
}

namespace {

// Candidate-set upkeep: `pos` names the record field that says where the
// candidate of that code sits in `set` (-1: absent).  The record comes from
// find_mut (it stays valid while the set changes: the set is another object);
// a drop moves the last candidate into the hole and looks its record up, which
// may clone a chunk, so `r` must not be used after a drop.
template <class C, class Rec>
void put_at(CowVec<C>& set, Rec* r, int32_t Rec::*pos, const C& c) {
  if (r->*pos >= 0) {
    set.set(size_t(r->*pos), c);
    return;
  }
  r->*pos = int32_t(set.size());
  set.push_back(c);
}

template <class C, class Rec>
void drop_at(CowVec<C>& set, FlatMap<Rec>& map, Rec* r, int32_t Rec::*pos) {
  const size_t p = size_t(r->*pos);
  r->*pos = -1;
  if (p + 1 != set.size()) {  // the last candidate fills the hole
    set.set(p, set.back());
    map.find_mut(set[p].code)->*pos = int32_t(p);
  }
  set.pop_back();
}

template <class C, class Rec>
void set_put(CowVec<C>& set, FlatMap<Rec>& map, int32_t Rec::*pos, uint64_t code, const C& c) {
  put_at(set, map.find_mut(code), pos, c);
}

template <class C, class Rec>
void set_drop(CowVec<C>& set, FlatMap<Rec>& map, int32_t Rec::*pos, uint64_t code) {
  drop_at(set, map, map.find_mut(code), pos);
}

}  // namespace

// -- incidence ---------------------------------------------------------------

void Tetra::edge_dec(int u, int w, int32_t by) {
  const uint64_t ec = P->edge_code(u, w);
  const size_t slot = edges.slot_of(ec);
  EdgeRec* e = &edges.value_mut(slot);
  if ((e->count -= by) > 0) return;
  const bool in32 = e->pos32 >= 0, inn = e->posn >= 0;
  // The drops write other records (no slot moves), and e is not used after them.
  if (in32) drop_at(c32, edges, e, &EdgeRec::pos32);
  if (inn) cn_drop(ec, P->diagonals.contains(ec));
  edges.erase_slot(slot);
  --degree[u];
  --degree[w];
}

void Tetra::face_erase(uint64_t code) {
  const size_t slot = faces.slot_of(code);
  FaceRec* f = &faces.value_mut(slot);
  if (f->pos >= 0) drop_at(c23, faces, f, &FaceRec::pos);  // writes another record, moves no slot
  faces.erase_slot(slot);
}

void Tetra::add_tet(const Tet& t) {
  ++ntets;
  zkey ^= tet_hash(P->n, t);
  FaceOf fs[4];
  faces_of(t, fs);
  for (const FaceOf& f : fs) {
    uint64_t code = P->face_code(f.x, f.y, f.z);
    if (FaceRec* r = faces.find_mut(code)) {
      r->a1 = f.apex;
    } else {
      faces.insert(code, FaceRec{f.apex, -1, -1});
      edge_inc_ref(f.x, f.y);
      edge_inc_ref(f.x, f.z);
      edge_inc_ref(f.y, f.z);
    }
  }
}

void Tetra::remove_tet(const Tet& t) {
  --ntets;
  zkey ^= tet_hash(P->n, t);
  FaceOf fs[4];
  faces_of(t, fs);
  for (const FaceOf& f : fs) {
    uint64_t code = P->face_code(f.x, f.y, f.z);
    FaceRec* r = faces.find_mut(code);
    if (r->a1 < 0) {
      face_erase(code);
      edge_dec(f.x, f.y);
      edge_dec(f.x, f.z);
      edge_dec(f.y, f.z);
    } else {
      if (r->a0 == f.apex) r->a0 = r->a1;
      r->a1 = -1;
    }
  }
}

// -- candidate sets ----------------------------------------------------------

void Tetra::c23_put(uint64_t code, const Cand23& c) { set_put(c23, faces, &FaceRec::pos, code, c); }
void Tetra::c23_drop(uint64_t code) { set_drop(c23, faces, &FaceRec::pos, code); }
void Tetra::c32_put(uint64_t code, const Cand32& c) { set_put(c32, edges, &EdgeRec::pos32, code, c); }
void Tetra::c32_drop(uint64_t code) { set_drop(c32, edges, &EdgeRec::pos32, code); }
void Tetra::cn_put(uint64_t code, bool diagonal, const CandN& c) {
  set_put(diagonal ? c22 : c44, edges, &EdgeRec::posn, code, c);
}
void Tetra::cn_drop(uint64_t code, bool diagonal) { set_drop(diagonal ? c22 : c44, edges, &EdgeRec::posn, code); }

bool Tetra::legal23(int a, int b, int c, Cand23* out) const {
  const uint64_t fc = P->face_code(a, b, c);
  const FaceRec* f = faces.find(fc);
  Cand23 cand;
  if (!f || !legal23_at(*f, fc, a, b, c, cand)) return false;
  if (out) *out = cand;
  return true;
}

bool Tetra::legal23_at(const FaceRec& f, uint64_t fc, int a, int b, int c, Cand23& out) const {
  if (f.a1 < 0) return false;
  int d = std::min(f.a0, f.a1), e = std::max(f.a0, f.a1);
  // d and e are on opposite sides of abc (a valid tetrahedralization), so only
  // "does line de meet the triangle's interior" is left to decide.
  int t = P->orient(d, e, a, b);
  if (t == 0 || P->orient(d, e, b, c) != t || P->orient(d, e, c, a) != t) return false;
  out = Cand23{fc, a, b, c, d, e};
  return true;
}

int Tetra::link(int u, int w, int x0, int* out, int maxk) const {
  if (u > w) std::swap(u, w);
  auto apexes = [&](int x, int& p, int& q) {
    int a = u, b = w, c = x;
    sort3(a, b, c);
    const FaceRec* f = faces.find(P->face_code(a, b, c));
    p = f->a0;
    q = f->a1;
  };
  int p, q;
  apexes(x0, p, q);
  int k = 0;
  out[k++] = x0;
  // Forward from x0 through p until the walk closes (internal edge) or ends (boundary).
  int prev = x0, cur = p;
  bool closed = false;
  while (true) {
    if (cur == x0) {
      closed = true;
      break;
    }
    if (k >= maxk) return -1;
    out[k++] = cur;
    int r, s;
    apexes(cur, r, s);
    int next = (r == prev) ? s : r;
    if (next < 0) break;
    prev = cur;
    cur = next;
  }
  if (closed || q < 0) return k;
  // A boundary edge's link is a path: x0 was inside it; collect the other side, reversed.
  std::vector<int> back;
  prev = x0;
  cur = q;
  while (cur >= 0) {
    if (k + int(back.size()) >= maxk) return -1;
    back.push_back(cur);
    int r, s;
    apexes(cur, r, s);
    int next = (r == prev) ? s : r;
    prev = cur;
    cur = next;
  }
  // Path order: back reversed, then the forward part.
  std::vector<int> path(back.rbegin(), back.rend());
  path.insert(path.end(), out, out + k);
  for (size_t i = 0; i < path.size(); ++i) out[i] = path[i];
  return int(path.size());
}

bool Tetra::legal32(int u, int w, int x0, Cand32* out) const {
  const uint64_t ec = P->edge_code(u, w);
  const EdgeRec* e = edges.find(ec);
  Cand32 cand;
  if (!e || !legal32_at(*e, ec, u, w, x0, cand)) return false;
  if (out) *out = cand;
  return true;
}

bool Tetra::legal32_at(const EdgeRec& e, uint64_t ec, int u, int w, int x0, Cand32& out) const {
  if (e.count != 3 || P->is_hull_edge(ec)) return false;
  // The link of a link-size-3 edge: x0 and the two apexes of face u-w-x0.
  int a = u, b = w, c = x0;
  sort3(a, b, c);
  const FaceRec* f = faces.find(P->face_code(a, b, c));
  a = x0;
  b = f->a0;
  c = f->a1;
  sort3(a, b, c);
  // With the three tets around uw present, "u, w strictly on opposite sides of
  // plane abc" is the same as "uw crosses the interior of abc".
  if (P->orient(a, b, c, u) * P->orient(a, b, c, w) >= 0) return false;
  out = Cand32{ec, u, w, a, b, c};
  return true;
}

bool Tetra::split22(int u, int w, int x0, CandN* out) const {
  const uint64_t ec = P->edge_code(u, w);
  const EdgeRec* e = edges.find(ec);
  if (!e || e->count != 3 || !P->diagonals.contains(ec)) return false;
  int lk[3];
  if (link(u, w, x0, lk, 3) != 3) return false;
  // Path b - x - d: the boundary faces u-w-b, u-w-d lie on the facet, u-w-x inside.
  int x = lk[1], b = std::min(lk[0], lk[2]), d = std::max(lk[0], lk[2]);
  {
    int p = u, q = w, r = x;
    sort3(p, q, r);
    const FaceRec* f = faces.find(P->face_code(p, q, r));
    if (!f || f->a1 < 0) return false;
  }
  // Two tets abc-x and acd-x (a = u, c = w); abcd convex: a and c strictly on opposite sides of plane bdx.
  if (P->orient(b, d, x, u) * P->orient(b, d, x, w) >= 0) return false;
  if (out) *out = CandN{ec, u, w, b, d, x, -1};
  return true;
}

bool Tetra::split44(int u, int w, int x0, CandN* out) const {
  const uint64_t ec = P->edge_code(u, w);
  const EdgeRec* e = edges.find(ec);
  if (!e || e->count != 4 || P->is_hull_edge(ec)) return false;
  int lk[4];
  if (link(u, w, x0, lk, 4) != 4) return false;
  // The two diagonals of the link cycle, the one through the smallest vertex
  // first (the reference kernels' order: when both are coplanar with uw and
  // both flips are legal, the two kernels then make the same one).
  int m = int(std::min_element(lk, lk + 4) - lk) % 2;
  for (int i : {m, 1 - m}) {
    int b = lk[i], d = lk[i + 2];
    if (P->orient(u, w, b, d) != 0) continue;
    int x = lk[1 - i], y = lk[3 - i];
    if (b > d) std::swap(b, d);
    if (x > y) std::swap(x, y);
    if (P->orient(b, d, x, u) * P->orient(b, d, x, w) < 0) {
      if (out) *out = CandN{ec, u, w, b, d, x, y};
      return true;
    }
  }
  return false;
}

void Tetra::check_face(int a, int b, int c) {
  const uint64_t fc = P->face_code(a, b, c);
  // One lookup serves the test and the upkeep (every caller has just written
  // this face, so find_mut clones nothing that find would not).
  FaceRec* f = faces.find_mut(fc);
  if (!f) return;  // an erased face has left c23 already
  check_face_at(f, fc, a, b, c);
}

void Tetra::check_face_at(FaceRec* f, uint64_t fc, int a, int b, int c) {
  Cand23 cand;
  if (legal23_at(*f, fc, a, b, c, cand))
    put_at(c23, f, &FaceRec::pos, cand);
  else if (f->pos >= 0)
    drop_at(c23, faces, f, &FaceRec::pos);
}

void Tetra::reapex_outer(const int abc[3], int d, int e, bool to_de) {
  // Outer face (abc[i], abc[j], z), z one of d, e: its tet on the flip's side has
  // the third of abc as apex before a 2-3 and the other of d, e after it (a 3-2
  // the other way).  Swapped and re-examined in one lookup, in the order the
  // candidate set has always seen them.
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      const int third = abc[3 - i - j];
      for (int z : {d, e}) {
        const int across = z == d ? e : d;
        const int old_apex = to_de ? third : across, new_apex = to_de ? across : third;
        int p = abc[i], q = abc[j], r = z;
        sort3(p, q, r);
        const uint64_t fc = P->face_code(p, q, r);
        FaceRec* f = faces.find_mut(fc);
        if (f->a0 == old_apex)
          f->a0 = new_apex;
        else
          f->a1 = new_apex;
        check_face_at(f, fc, p, q, r);
      }
    }
}

void Tetra::check_edge(int u, int w, int x0) {
  if (u > w) std::swap(u, w);
  const uint64_t ec = P->edge_code(u, w);
  EdgeRec* e = edges.find_mut(ec);
  if (!e) return;  // an erased edge has left its sets already
  Cand32 cand;
  if (legal32_at(*e, ec, u, w, x0, cand))
    put_at(c32, e, &EdgeRec::pos32, cand);
  else if (e->pos32 >= 0)
    drop_at(c32, edges, e, &EdgeRec::pos32);
  if (P->degenerate) check_neutral(u, w, x0);
}

void Tetra::check_neutral(int u, int w, int x0) {
  if (u > w) std::swap(u, w);
  const uint64_t ec = P->edge_code(u, w);
  const EdgeRec* e = edges.find(ec);
  if (!e) return;
  const bool was = e->posn >= 0;
  const bool diagonal = P->diagonals.contains(ec);
  CandN cand;
  bool ok = diagonal ? split22(u, w, x0, &cand) : split44(u, w, x0, &cand);
  if (ok)
    cn_put(ec, diagonal, cand);
  else if (was)
    cn_drop(ec, diagonal);
}

int Tetra::link_vertex(uint64_t ec) const {
  const int n = P->n;
  const int u = int(ec / uint64_t(n)), w = int(ec % uint64_t(n));
  // x is a link vertex iff face uwx exists: at most n probes, where a pass over the
  // faces decoded every face's three vertices (two 64-bit divisions each).
  for (int x = 0; x < n; ++x) {
    if (x == u || x == w) continue;
    int a = u, b = w, c = x;
    sort3(a, b, c);
    if (faces.contains(P->face_code(a, b, c))) return x;
  }
  return -1;
}

namespace {

// Point indices are below 2^21 (Problem allows 2,000,000), so three of them pack
// into one 64-bit key and the sorts below move and compare plain integers.
constexpr int kBits = 21;
constexpr uint64_t kLow = (uint64_t(1) << kBits) - 1;
inline uint64_t pack3(int x, int y, int z) {
  return uint64_t(x) << (2 * kBits) | uint64_t(y) << kBits | uint64_t(z);
}

// Every edge of the given tets once (u < w), with one of its link vertices (the
// least: which one does not matter, a link walked from any of them is the same
// link), in (u, w) order; `key` orders by (u, w).
struct EdgeWithLink {
  uint64_t key;  // u << 21 | w
  int u, w, x0;
};
std::vector<EdgeWithLink> edges_of(const std::vector<Tet>& tets) {
  std::vector<uint64_t> keys;
  keys.reserve(6 * tets.size());
  for (const Tet& t : tets)
    for (const auto& k : kEdgeOf) keys.push_back(pack3(t[k[0]], t[k[1]], t[k[2]]));
  std::sort(keys.begin(), keys.end());
  std::vector<EdgeWithLink> out;
  out.reserve(keys.size());
  for (uint64_t k : keys) {
    const uint64_t uw = k >> kBits;
    if (!out.empty() && out.back().key == uw) continue;
    out.push_back({uw, int(uw >> kBits), int(uw & kLow), int(k & kLow)});
  }
  return out;
}

// Every face of the given tets once, as sorted corners, in corner order.
struct FaceCorners {
  std::array<int, 3> v;
  const int& operator[](size_t i) const { return v[i]; }
};
std::vector<FaceCorners> faces_of_tets(const std::vector<Tet>& tets) {
  std::vector<uint64_t> keys;
  keys.reserve(4 * tets.size());
  for (const Tet& t : tets) {
    FaceOf fs[4];
    faces_of(t, fs);
    for (const FaceOf& f : fs) keys.push_back(pack3(f.x, f.y, f.z));
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<FaceCorners> out;
  out.reserve(keys.size());
  for (uint64_t k : keys) out.push_back({{int(k >> (2 * kBits)), int((k >> kBits) & kLow), int(k & kLow)}});
  return out;
}

}  // namespace

void Tetra::build_candidates() {
  c23.clear();
  c32.clear();
  c22.clear();
  c44.clear();
  // Sorted codes give the canonical (history-free) candidate order: faces and
  // edges are visited in code order (sorted corners are sorted codes).
  const std::vector<Tet> all = tets();
  for (const auto& f : faces_of_tets(all)) check_face(f[0], f[1], f[2]);
  for (const EdgeWithLink& e : edges_of(all)) check_edge(e.u, e.w, e.x0);
}

Tetra::Codes Tetra::recompute() const {
  Codes out;
  const std::vector<Tet> all = tets();
  for (const auto& f : faces_of_tets(all))
    if (legal23(f[0], f[1], f[2], nullptr)) out.c23.push_back(P->face_code(f[0], f[1], f[2]));
  for (const EdgeWithLink& e : edges_of(all)) {
    const uint64_t ec = P->edge_code(e.u, e.w);
    if (legal32(e.u, e.w, e.x0, nullptr)) out.c32.push_back(ec);
    if (P->degenerate) {
      if (split22(e.u, e.w, e.x0, nullptr)) out.c22.push_back(ec);
      if (split44(e.u, e.w, e.x0, nullptr)) out.c44.push_back(ec);
    }
  }
  for (auto* v : {&out.c23, &out.c32, &out.c22, &out.c44}) std::sort(v->begin(), v->end());
  return out;
}

// -- flips -------------------------------------------------------------------

EdgeRec* Tetra::edge_inc_ref(int u, int w, int32_t by) {
  uint64_t ec = P->edge_code(u, w);
  if (EdgeRec* e = edges.find_mut(ec)) {
    e->count += by;
    return e;
  }
  ++degree[u];
  ++degree[w];
  return &edges.insert(ec, EdgeRec{by, -1, -1});
}

namespace {

// The ten faces and ten edges on five vertices: what a 2-3 or 3-2 flip touches.
// Loading them all at once lets the cache misses of a large tetrahedralization
// overlap instead of coming one lookup at a time.
void prefetch_five(const Problem& P, const FlatMap<FaceRec>& faces, const FlatMap<EdgeRec>& edges, const int v[5]) {
  int s[5] = {v[0], v[1], v[2], v[3], v[4]};
  std::sort(s, s + 5);
  for (int i = 0; i < 5; ++i)
    for (int j = i + 1; j < 5; ++j) {
      edges.prefetch(P.edge_code(s[i], s[j]));
      P.hull_edges.prefetch(P.edge_code(s[i], s[j]));
      for (int k = j + 1; k < 5; ++k) faces.prefetch(P.face_code(s[i], s[j], s[k]));
    }
}

}  // namespace

void Tetra::flip23(const Cand23& cand) {
  const int a = cand.a, b = cand.b, c = cand.c, d = cand.d, e = cand.e;
  const int n = P->n;
  {
    const int v[5] = {a, b, c, d, e};
    if (faces.capacity() > kPrefetchFrom) prefetch_five(*P, faces, edges, v);
  }
  face_erase(cand.code);
  edge_dec(a, b);
  edge_dec(b, c);
  edge_dec(a, c);
  // The new faces xde and the edges xd, xe; these gained a link vertex, so their
  // links have at least four vertices now and they leave c32.
  const int tri[3][3] = {{a, b, c}, {b, a, c}, {c, a, b}};  // x and the apexes of xde
  for (const auto& t : tri) {
    int x = t[0], y = d, z = e;
    sort3(x, y, z);
    faces.insert(P->face_code(x, y, z), FaceRec{t[1], t[2], -1});
    if (EdgeRec* r = edge_inc_ref(t[0], d); r->pos32 >= 0) drop_at(c32, edges, r, &EdgeRec::pos32);
    if (EdgeRec* r = edge_inc_ref(t[0], e); r->pos32 >= 0) drop_at(c32, edges, r, &EdgeRec::pos32);
  }
  // The only edge inserted (its place in the table is what one insert gives); nothing
  // below inserts or erases an edge before its record is used.
  EdgeRec* de_rec = edge_inc_ref(d, e, 3);
  ntets += 1;
  zkey ^= five_key(n, a, b, c, d, e);
  // What else can have changed: the six outer faces keep their tet across and
  // change the apex on this side (made and re-examined here); de is new and its
  // 3-2 (the reverse flip) is legal; ab, bc, ca lost a link vertex.  The new
  // faces xde are never legal: de crossing abc and, say, bc crossing ade would be
  // two affine dependencies of the five points with incompatible signs, where
  // five points spanning space have only one (Radon's partition is unique).
  const int abc[3] = {a, b, c};
  reapex_outer(abc, d, e, true);
  put_at(c32, de_rec, &EdgeRec::pos32, Cand32{P->edge_code(d, e), d, e, a, b, c});
  check_edge(a, b, d);
  check_edge(b, c, d);
  check_edge(a, c, d);
  if (P->degenerate) {
    for (int x : abc) {
      int other = x == a ? b : a;  // in tet abde or acde with x, d and e
      check_neutral(x, d, other);
      check_neutral(x, e, other);
    }
    check_neutral(d, e, a);
  }
}

void Tetra::flip32(const Cand32& cand) {
  const int d = cand.d, e = cand.e, a = cand.a, b = cand.b, c = cand.c;
  const int n = P->n;
  {
    const int v[5] = {a, b, c, d, e};
    if (faces.capacity() > kPrefetchFrom) prefetch_five(*P, faces, edges, v);
  }
  const int abc[3] = {a, b, c};
  for (int x : abc) {
    int p = x, q = d, r = e;
    sort3(p, q, r);
    face_erase(P->face_code(p, q, r));
    edge_dec(x, d);
    edge_dec(x, e);
  }
  edge_dec(d, e, 3);  // the only edge erased, and the flip's own candidate: it leaves c32 here
  const uint64_t fc = P->face_code(a, b, c);
  FaceRec* abc_rec = &faces.insert(fc, FaceRec{d, e, -1});  // valid until the next write to faces
  // ab, bc, ca gained a link vertex (four or more now): they leave c32.
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      if (EdgeRec* r = edge_inc_ref(abc[i], abc[j]); r->pos32 >= 0) drop_at(c32, edges, r, &EdgeRec::pos32);
    }
  ntets -= 1;
  zkey ^= five_key(n, a, b, c, d, e);
  // The mirror image of flip23: ade, bde, cde and de are gone; abc is new and its
  // 2-3 is the reverse flip; the six outer faces change the apex across abc;
  // the six edges from a, b, c to d, e lost a link vertex.
  put_at(c23, abc_rec, &FaceRec::pos, Cand23{fc, a, b, c, d, e});
  reapex_outer(abc, d, e, false);
  for (int x : abc) {
    int other = x == a ? b : a;  // in tet abcd and abce with x
    check_edge(x, d, other);
    check_edge(x, e, other);
  }
  if (P->degenerate) {
    check_neutral(a, b, c);
    check_neutral(b, c, a);
    check_neutral(a, c, b);
  }
}

void Tetra::flip22(const CandN& cand) {
  const int a = cand.a, c = cand.c, b = cand.b, d = cand.d, x = cand.x;
  replace({sort4(a, b, c, x), sort4(a, c, d, x)}, {sort4(a, b, d, x), sort4(b, c, d, x)});
}

void Tetra::flip44(const CandN& cand) {
  const int a = cand.a, c = cand.c, b = cand.b, d = cand.d, x = cand.x, y = cand.y;
  replace({sort4(a, b, c, x), sort4(a, c, d, x), sort4(a, b, c, y), sort4(a, c, d, y)},
          {sort4(a, b, d, x), sort4(b, c, d, x), sort4(a, b, d, y), sort4(b, c, d, y)});
}

void Tetra::replace(const std::vector<Tet>& old_tets, const std::vector<Tet>& new_tets) {
  // Removing first keeps every face at two apexes or fewer throughout.
  for (const Tet& t : old_tets) remove_tet(t);
  for (const Tet& t : new_tets) add_tet(t);
  // Faces whose apexes changed are faces of the old or new tets; edges whose
  // links changed are edges of those faces.
  std::vector<Tet> both(old_tets);
  both.insert(both.end(), new_tets.begin(), new_tets.end());
  for (const auto& f : faces_of_tets(both)) check_face(f[0], f[1], f[2]);
  // Edges of new tets come with a link vertex; an edge of old tets only that
  // survives (not seen in flips, nor in crossover in general position) needs a scan.
  std::vector<EdgeWithLink> fresh = edges_of(new_tets);
  for (const EdgeWithLink& e : fresh) check_edge(e.u, e.w, e.x0);
  for (const EdgeWithLink& e : edges_of(old_tets)) {
    const uint64_t ec = P->edge_code(e.u, e.w);
    if (!edges.contains(ec)) continue;
    bool seen = std::binary_search(fresh.begin(), fresh.end(), e,
                                   [](const EdgeWithLink& x, const EdgeWithLink& y) { return x.key < y.key; });
    if (seen) continue;
    ++link_scans;
    check_edge(e.u, e.w, link_vertex(ec));
  }
}

}  // namespace mintet

#include "tetra.hpp"

#include <algorithm>
#include <stdexcept>

namespace mintet {

namespace {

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
  Tet t = {a, b, c, d};
  std::sort(t.begin(), t.end());
  return t;
}

uint64_t tet_hash(int n, const Tet& t) {
  // Nested mixing: an XOR of these over two different tet sets is equal only by accident.
  uint64_t f = (uint64_t(t[0]) * n + t[1]) * n + t[2];
  return splitmix(splitmix(f) + uint64_t(t[3]));
}

Tetra::Tetra(std::shared_ptr<const Problem> problem, std::vector<Tet> tets)
    : P(std::move(problem)), faces(3 * tets.size() + P->n), edges(2 * tets.size() + 3 * P->n), degree(P->n, 0) {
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
  for (const auto& s : faces.slots()) {
    if (s.key == kEmpty) continue;
    int a = int(s.key / (n * n)), b = int((s.key / n) % n), c = int(s.key % n);
    if (s.val.a0 > c) out.push_back({a, b, c, s.val.a0});
    if (s.val.a1 > c) out.push_back({a, b, c, s.val.a1});
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool Tetra::has_tet(const Tet& t) const {
  const FaceRec* f = faces.find(P->face_code(t[0], t[1], t[2]));
  return f && (f->a0 == t[3] || f->a1 == t[3]);
}

// -- incidence ---------------------------------------------------------------

void Tetra::edge_inc(int u, int w) {
  uint64_t ec = P->edge_code(u, w);
  if (EdgeRec* e = edges.find(ec)) {
    ++e->count;
    return;
  }
  edges.insert(ec, EdgeRec{1, -1, -1});
  ++degree[u];
  ++degree[w];
}

void Tetra::edge_dec(int u, int w) {
  uint64_t ec = P->edge_code(u, w);
  EdgeRec* e = edges.find(ec);
  if (--e->count > 0) return;
  if (e->pos32 >= 0) c32_drop(*e);
  if (e->posn >= 0) cn_drop(*e, P->diagonals.contains(ec));
  edges.erase(ec);
  --degree[u];
  --degree[w];
}

void Tetra::face_erase(uint64_t code) {
  FaceRec* f = faces.find(code);
  if (f->pos >= 0) c23_drop(*f);
  faces.erase(code);
}

void Tetra::add_tet(const Tet& t) {
  ++ntets;
  zkey ^= tet_hash(P->n, t);
  FaceOf fs[4];
  faces_of(t, fs);
  for (const FaceOf& f : fs) {
    uint64_t code = P->face_code(f.x, f.y, f.z);
    if (FaceRec* r = faces.find(code)) {
      r->a1 = f.apex;
    } else {
      faces.insert(code, FaceRec{f.apex, -1, -1});
      edge_inc(f.x, f.y);
      edge_inc(f.x, f.z);
      edge_inc(f.y, f.z);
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
    FaceRec* r = faces.find(code);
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

void Tetra::swap_apex(int x, int y, int z, int old_apex, int new_apex) {
  sort3(x, y, z);
  FaceRec* f = faces.find(P->face_code(x, y, z));
  if (f->a0 == old_apex)
    f->a0 = new_apex;
  else
    f->a1 = new_apex;
}

// -- candidate sets ----------------------------------------------------------

void Tetra::c23_put(FaceRec& f, const Cand23& c) {
  if (f.pos >= 0) {
    c23[size_t(f.pos)] = c;
    return;
  }
  f.pos = int32_t(c23.size());
  c23.push_back(c);
}

void Tetra::c23_drop(FaceRec& f) {
  size_t p = size_t(f.pos);
  f.pos = -1;
  if (p + 1 != c23.size()) {
    c23[p] = c23.back();
    faces.find(c23[p].code)->pos = int32_t(p);
  }
  c23.pop_back();
}

void Tetra::c32_put(EdgeRec& e, const Cand32& c) {
  if (e.pos32 >= 0) {
    c32[size_t(e.pos32)] = c;
    return;
  }
  e.pos32 = int32_t(c32.size());
  c32.push_back(c);
}

void Tetra::c32_drop(EdgeRec& e) {
  size_t p = size_t(e.pos32);
  e.pos32 = -1;
  if (p + 1 != c32.size()) {
    c32[p] = c32.back();
    edges.find(c32[p].code)->pos32 = int32_t(p);
  }
  c32.pop_back();
}

void Tetra::cn_put(EdgeRec& e, bool diagonal, const CandN& c) {
  std::vector<CandN>& set = diagonal ? c22 : c44;
  if (e.posn >= 0) {
    set[size_t(e.posn)] = c;
    return;
  }
  e.posn = int32_t(set.size());
  set.push_back(c);
}

void Tetra::cn_drop(EdgeRec& e, bool diagonal) {
  std::vector<CandN>& set = diagonal ? c22 : c44;
  size_t p = size_t(e.posn);
  e.posn = -1;
  if (p + 1 != set.size()) {
    set[p] = set.back();
    edges.find(set[p].code)->posn = int32_t(p);
  }
  set.pop_back();
}

bool Tetra::legal23(uint64_t fc, Cand23* out) const {
  const FaceRec* f = faces.find(fc);
  if (!f || f->a1 < 0) return false;
  const uint64_t n = uint64_t(P->n);
  int a = int(fc / (n * n)), b = int((fc / n) % n), c = int(fc % n);
  int d = std::min(f->a0, f->a1), e = std::max(f->a0, f->a1);
  // d and e are on opposite sides of abc (a valid tetrahedralization), so only
  // "does line de meet the triangle's interior" is left to decide.
  int t = P->orient(d, e, a, b);
  if (t == 0 || P->orient(d, e, b, c) != t || P->orient(d, e, c, a) != t) return false;
  if (out) *out = Cand23{fc, d, e};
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

bool Tetra::legal32(uint64_t ec, int x0, Cand32* out) const {
  const EdgeRec* e = edges.find(ec);
  if (!e || e->count != 3 || P->is_hull_edge(ec)) return false;
  const uint64_t n = uint64_t(P->n);
  int d = int(ec / n), w = int(ec % n);
  int lk[3];
  if (link(d, w, x0, lk, 3) != 3) return false;
  int a = lk[0], b = lk[1], c = lk[2];
  sort3(a, b, c);
  // With the three tets around dw present, "d, w strictly on opposite sides of
  // plane abc" is the same as "dw crosses the interior of abc".
  if (P->orient(a, b, c, d) * P->orient(a, b, c, w) >= 0) return false;
  if (out) *out = Cand32{ec, a, b, c};
  return true;
}

bool Tetra::split22(uint64_t ec, int x0, CandN* out) const {
  const EdgeRec* e = edges.find(ec);
  if (!e || e->count != 3 || !P->diagonals.contains(ec)) return false;
  const uint64_t n = uint64_t(P->n);
  int a = int(ec / n), c = int(ec % n);
  int lk[3];
  if (link(a, c, x0, lk, 3) != 3) return false;
  // Path b - x - d: the boundary faces acb, acd lie on the facet, acx inside.
  int x = lk[1], b = std::min(lk[0], lk[2]), d = std::max(lk[0], lk[2]);
  {
    int p = a, q = c, r = x;
    sort3(p, q, r);
    const FaceRec* f = faces.find(P->face_code(p, q, r));
    if (!f || f->a1 < 0) return false;
  }
  // Two tets abc-x and acd-x; abcd convex: a and c strictly on opposite sides of plane bdx.
  if (P->orient(b, d, x, a) * P->orient(b, d, x, c) >= 0) return false;
  if (out) *out = CandN{ec, b, d, x, -1};
  return true;
}

bool Tetra::split44(uint64_t ec, int x0, CandN* out) const {
  const EdgeRec* e = edges.find(ec);
  if (!e || e->count != 4 || P->is_hull_edge(ec)) return false;
  const uint64_t n = uint64_t(P->n);
  int a = int(ec / n), c = int(ec % n);
  int lk[4];
  if (link(a, c, x0, lk, 4) != 4) return false;
  // The two diagonals of the link cycle, the one through the smallest vertex
  // first (the reference engine's order: when both are coplanar with ac and
  // both flips are legal, the two engines then make the same one).
  int m = int(std::min_element(lk, lk + 4) - lk) % 2;
  for (int i : {m, 1 - m}) {
    int b = lk[i], d = lk[i + 2];
    if (P->orient(a, c, b, d) != 0) continue;
    int x = lk[1 - i], y = lk[3 - i];
    if (b > d) std::swap(b, d);
    if (x > y) std::swap(x, y);
    if (P->orient(b, d, x, a) * P->orient(b, d, x, c) < 0) {
      if (out) *out = CandN{ec, b, d, x, y};
      return true;
    }
  }
  return false;
}

void Tetra::check_face(int a, int b, int c) {
  uint64_t fc = P->face_code(a, b, c);
  FaceRec* f = faces.find(fc);
  if (!f) return;  // an erased face has left c23 already
  Cand23 cand;
  if (legal23(fc, &cand))
    c23_put(*f, cand);
  else if (f->pos >= 0)
    c23_drop(*f);
}

void Tetra::check_edge(int u, int w, int x0) {
  uint64_t ec = P->edge_code(u, w);
  EdgeRec* e = edges.find(ec);
  if (!e) return;  // an erased edge has left its sets already
  Cand32 cand;
  if (legal32(ec, x0, &cand))
    c32_put(*e, cand);
  else if (e->pos32 >= 0)
    c32_drop(*e);
  if (P->degenerate) check_neutral(u, w, x0, e);
}

void Tetra::check_neutral(int u, int w, int x0, const EdgeRec* e) {
  uint64_t ec = P->edge_code(u, w);
  bool diagonal = P->diagonals.contains(ec);
  CandN cand;
  bool ok = diagonal ? split22(ec, x0, &cand) : split44(ec, x0, &cand);
  EdgeRec* m = const_cast<EdgeRec*>(e);
  if (ok)
    cn_put(*m, diagonal, cand);
  else if (m->posn >= 0)
    cn_drop(*m, diagonal);
}

int Tetra::link_vertex(uint64_t ec) const {
  const uint64_t n = uint64_t(P->n);
  int u = int(ec / n), w = int(ec % n);
  for (const auto& s : faces.slots()) {
    if (s.key == kEmpty) continue;
    int a = int(s.key / (n * n)), b = int((s.key / n) % n), c = int(s.key % n);
    int hits = (a == u || a == w) + (b == u || b == w) + (c == u || c == w);
    if (hits == 2) return (a != u && a != w) ? a : (b != u && b != w) ? b : c;
  }
  return -1;
}

void Tetra::build_candidates() {
  c23.clear();
  c32.clear();
  c22.clear();
  c44.clear();
  const uint64_t n = uint64_t(P->n);
  // Codes in sorted order give the canonical (history-free) candidate order.
  std::vector<uint64_t> fcodes;
  fcodes.reserve(faces.size());
  for (const auto& s : faces.slots())
    if (s.key != kEmpty) fcodes.push_back(s.key);
  std::sort(fcodes.begin(), fcodes.end());
  for (uint64_t fc : fcodes) {
    Cand23 cand;
    if (legal23(fc, &cand)) c23_put(*faces.find(fc), cand);
  }
  // Each edge with one link vertex, from the tets (sorted by edge code).
  std::vector<std::pair<uint64_t, int>> ecodes;
  ecodes.reserve(size_t(6 * ntets));
  for (const Tet& t : tets())
    for (const auto& k : kEdgeOf) ecodes.emplace_back(P->edge_code(t[k[0]], t[k[1]]), t[k[2]]);
  std::sort(ecodes.begin(), ecodes.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  for (size_t i = 0; i < ecodes.size(); ++i) {
    if (i > 0 && ecodes[i].first == ecodes[i - 1].first) continue;
    uint64_t ec = ecodes[i].first;
    check_edge(int(ec / n), int(ec % n), ecodes[i].second);
  }
}

Tetra::Codes Tetra::recompute() const {
  Codes out;
  const uint64_t n = uint64_t(P->n);
  for (const auto& s : faces.slots())
    if (s.key != kEmpty && legal23(s.key, nullptr)) out.c23.push_back(s.key);
  std::vector<std::pair<uint64_t, int>> ecodes;
  for (const Tet& t : tets())
    for (const auto& k : kEdgeOf) ecodes.emplace_back(P->edge_code(t[k[0]], t[k[1]]), t[k[2]]);
  std::sort(ecodes.begin(), ecodes.end());
  for (size_t i = 0; i < ecodes.size(); ++i) {
    if (i > 0 && ecodes[i].first == ecodes[i - 1].first) continue;
    uint64_t ec = ecodes[i].first;
    int x0 = ecodes[i].second;
    if (legal32(ec, x0, nullptr)) out.c32.push_back(ec);
    if (P->degenerate) {
      if (split22(ec, x0, nullptr)) out.c22.push_back(ec);
      if (split44(ec, x0, nullptr)) out.c44.push_back(ec);
    }
  }
  (void)n;
  for (auto* v : {&out.c23, &out.c32, &out.c22, &out.c44}) std::sort(v->begin(), v->end());
  return out;
}

// -- flips -------------------------------------------------------------------

void Tetra::flip23(const Cand23& cand) {
  const uint64_t n = uint64_t(P->n);
  const uint64_t fc = cand.code;
  const int a = int(fc / (n * n)), b = int((fc / n) % n), c = int(fc % n);
  const int d = cand.d, e = cand.e;
  // The six outer faces keep their tet across and change the apex on this side.
  swap_apex(a, b, d, c, e);
  swap_apex(b, c, d, a, e);
  swap_apex(a, c, d, b, e);
  swap_apex(a, b, e, c, d);
  swap_apex(b, c, e, a, d);
  swap_apex(a, c, e, b, d);
  face_erase(fc);
  edge_dec(a, b);
  edge_dec(b, c);
  edge_dec(a, c);
  const int tri[3][3] = {{a, b, c}, {b, a, c}, {c, a, b}};  // x and the other two (apexes of xde)
  for (const auto& t : tri) {
    int x = t[0], y = d, z = e;
    sort3(x, y, z);
    faces.insert(P->face_code(x, y, z), FaceRec{t[1], t[2], -1});
    edge_inc(t[0], d);
    edge_inc(t[0], e);
    edge_inc(d, e);
  }
  ntets += 1;
  zkey ^= tet_hash(P->n, sort4(a, b, c, d)) ^ tet_hash(P->n, sort4(a, b, c, e)) ^
          tet_hash(P->n, sort4(a, b, d, e)) ^ tet_hash(P->n, sort4(b, c, d, e)) ^ tet_hash(P->n, sort4(a, c, d, e));
  // What can have changed: abc is gone; the three new faces and the six outer
  // faces have new apexes; de is new and its 3-2 (the reverse flip) is legal;
  // ab, bc, ca lost a link vertex; the six edges from a, b, c to d, e gained one,
  // so their links have at least four vertices now.
  const int abc[3] = {a, b, c};
  for (int x : abc) {
    int p = x, q = d, r = e;
    sort3(p, q, r);
    check_face(p, q, r);
  }
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      int x = abc[i], y = abc[j];
      for (int z : {d, e}) {
        int p = x, q = y, r = z;
        sort3(p, q, r);
        check_face(p, q, r);
      }
    }
  {
    EdgeRec* de = edges.find(P->edge_code(d, e));
    c32_put(*de, Cand32{P->edge_code(d, e), a, b, c});
  }
  for (int x : abc)
    for (int y : {d, e}) {
      EdgeRec* r = edges.find(P->edge_code(x, y));
      if (r->pos32 >= 0) c32_drop(*r);
    }
  check_edge(a, b, d);
  check_edge(b, c, d);
  check_edge(a, c, d);
  if (P->degenerate) {
    for (int x : abc) {
      int other = x == a ? b : a;
      check_neutral(x, d, other, edges.find(P->edge_code(x, d)));
      check_neutral(x, e, other, edges.find(P->edge_code(x, e)));
    }
    check_neutral(d, e, a, edges.find(P->edge_code(d, e)));
  }
}

void Tetra::flip32(const Cand32& cand) {
  const uint64_t n = uint64_t(P->n);
  const uint64_t ec = cand.code;
  const int d = int(ec / n), e = int(ec % n);
  const int a = cand.a, b = cand.b, c = cand.c;
  swap_apex(a, b, d, e, c);
  swap_apex(b, c, d, e, a);
  swap_apex(a, c, d, e, b);
  swap_apex(a, b, e, d, c);
  swap_apex(b, c, e, d, a);
  swap_apex(a, c, e, d, b);
  const int abc[3] = {a, b, c};
  for (int x : abc) {
    int p = x, q = d, r = e;
    sort3(p, q, r);
    face_erase(P->face_code(p, q, r));
    edge_dec(x, d);
    edge_dec(x, e);
    edge_dec(d, e);
  }
  faces.insert(P->face_code(a, b, c), FaceRec{d, e, -1});
  edge_inc(a, b);
  edge_inc(b, c);
  edge_inc(a, c);
  ntets -= 1;
  zkey ^= tet_hash(P->n, sort4(a, b, c, d)) ^ tet_hash(P->n, sort4(a, b, c, e)) ^
          tet_hash(P->n, sort4(a, b, d, e)) ^ tet_hash(P->n, sort4(b, c, d, e)) ^ tet_hash(P->n, sort4(a, c, d, e));
  // The mirror image of flip23: ade, bde, cde and de are gone; abc is new and its
  // 2-3 is the reverse flip; ab, bc, ca gained a link vertex (four or more now);
  // the six edges from a, b, c to d, e lost one.
  {
    FaceRec* f = faces.find(P->face_code(a, b, c));
    c23_put(*f, Cand23{P->face_code(a, b, c), std::min(d, e), std::max(d, e)});
  }
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      for (int z : {d, e}) {
        int p = abc[i], q = abc[j], r = z;
        sort3(p, q, r);
        check_face(p, q, r);
      }
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      EdgeRec* r = edges.find(P->edge_code(abc[i], abc[j]));
      if (r->pos32 >= 0) c32_drop(*r);
    }
  for (int x : abc) {
    int other = x == a ? b : a;
    check_edge(x, d, other);
    check_edge(x, e, other);
  }
  if (P->degenerate) {
    check_neutral(a, b, c, edges.find(P->edge_code(a, b)));
    check_neutral(b, c, a, edges.find(P->edge_code(b, c)));
    check_neutral(a, c, b, edges.find(P->edge_code(a, c)));
  }
}

void Tetra::flip22(const CandN& cand) {
  const uint64_t n = uint64_t(P->n);
  const int a = int(cand.code / n), c = int(cand.code % n), b = cand.b, d = cand.d, x = cand.x;
  replace({sort4(a, b, c, x), sort4(a, c, d, x)}, {sort4(a, b, d, x), sort4(b, c, d, x)});
}

void Tetra::flip44(const CandN& cand) {
  const uint64_t n = uint64_t(P->n);
  const int a = int(cand.code / n), c = int(cand.code % n), b = cand.b, d = cand.d, x = cand.x, y = cand.y;
  replace({sort4(a, b, c, x), sort4(a, c, d, x), sort4(a, b, c, y), sort4(a, c, d, y)},
          {sort4(a, b, d, x), sort4(b, c, d, x), sort4(a, b, d, y), sort4(b, c, d, y)});
}

void Tetra::replace(const std::vector<Tet>& old_tets, const std::vector<Tet>& new_tets) {
  // Removing first keeps every face at two apexes or fewer throughout.
  for (const Tet& t : old_tets) remove_tet(t);
  for (const Tet& t : new_tets) add_tet(t);
  // Faces whose apexes changed are faces of the old or new tets; edges whose
  // links changed are edges of those faces.
  std::vector<uint64_t> fcodes;
  std::vector<std::pair<uint64_t, int>> ecodes;  // edge, a link vertex (-1: unknown)
  fcodes.reserve(4 * (old_tets.size() + new_tets.size()));
  for (const auto* group : {&old_tets, &new_tets})
    for (const Tet& t : *group) {
      FaceOf fs[4];
      faces_of(t, fs);
      for (const FaceOf& f : fs) fcodes.push_back(P->face_code(f.x, f.y, f.z));
      const bool added = group == &new_tets;
      for (const auto& k : kEdgeOf) ecodes.emplace_back(P->edge_code(t[k[0]], t[k[1]]), added ? t[k[2]] : -1);
    }
  std::sort(fcodes.begin(), fcodes.end());
  fcodes.erase(std::unique(fcodes.begin(), fcodes.end()), fcodes.end());
  const uint64_t n = uint64_t(P->n);
  for (uint64_t fc : fcodes) check_face(int(fc / (n * n)), int((fc / n) % n), int(fc % n));
  // Known link vertices first within each edge, so that one is used when there is one.
  std::sort(ecodes.begin(), ecodes.end(), [](const auto& x, const auto& y) {
    return x.first != y.first ? x.first < y.first : x.second > y.second;
  });
  for (size_t i = 0; i < ecodes.size(); ++i) {
    if (i > 0 && ecodes[i].first == ecodes[i - 1].first) continue;
    uint64_t ec = ecodes[i].first;
    if (!edges.contains(ec)) continue;
    int x0 = ecodes[i].second;
    if (x0 < 0) {
      // An edge of old tets only that survives: its link is found by a scan.
      ++link_scans;
      x0 = link_vertex(ec);
    }
    check_edge(int(ec / n), int(ec % n), x0);
  }
}

}  // namespace mintet

// A tetrahedralization of one Problem's points, with incremental flip candidates.
//
// Flat data only (the design of mintet/reference/tetra.py, in arrays):
//   faces: triangle code -> the apexes of its one or two tets (and its slot in c23);
//   edges: edge code -> its link size (the number of faces on it) and its candidate slots;
//   degree: vertex degree in the edge graph; ntets, zkey (XOR fingerprint of the tet set).
// The tets themselves are implicit: tet abcd (a < b < c < d) is apex d of face abc.
// Links are not stored: the link of an edge is walked through `faces` from one
// known link vertex, and every place that re-examines an edge knows one (the
// other two vertices of a tet on it).
//
// Candidate sets hold the legal flips with what applying them needs (apexes,
// link, split), in vectors with O(1) insert / remove / uniform choice; after any
// change they equal a from-scratch recomputation (as sets; order is history).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "flatmap.hpp"
#include "problem.hpp"

namespace mintet {

using Tet = std::array<int, 4>;  // sorted

struct FaceRec {
  int32_t a0, a1;  // apexes; a1 = -1 on a boundary face
  int32_t pos;     // index in c23, or -1
};

struct EdgeRec {
  int32_t count;  // faces on the edge (= link size)
  int32_t pos32;  // index in c32, or -1
  int32_t posn;   // index in c22 (hull diagonal) or c44 (internal edge), or -1
};

// Candidates carry their vertices: decoding a code costs two 64-bit divisions.
struct Cand23 {
  uint64_t code;        // face abc
  int32_t a, b, c;      // sorted
  int32_t d, e;         // its apexes, d < e
};

struct Cand32 {
  uint64_t code;        // edge de
  int32_t d, e;         // d < e
  int32_t a, b, c;      // its link, sorted
};

// 2-2 on boundary diagonal ac (tets abc-x, acd-x) or 4-4 on internal edge ac
// across the coplanar convex quadrilateral abcd (tets abc-x, acd-x, abc-y, acd-y).
struct CandN {
  uint64_t code;        // edge ac
  int32_t a, c;         // a < c
  int32_t b, d, x, y;   // y = -1 for 2-2
};

enum FlipKind : int { kNone = 0, k23 = 23, k32 = 32, k22 = 22, k44 = 44 };

class Tetra {
 public:
  Tetra(std::shared_ptr<const Problem> problem, std::vector<Tet> tets);

  std::shared_ptr<const Problem> P;
  FlatMap<FaceRec> faces;
  FlatMap<EdgeRec> edges;
  std::vector<int32_t> degree;
  int64_t ntets = 0;
  uint64_t zkey = 0;
  CowVec<Cand23> c23;
  CowVec<Cand32> c32;
  CowVec<CandN> c22, c44;  // degenerate problems only

  int n() const { return P->n; }
  int64_t internal_edges() const { return int64_t(edges.size()) - (3 * int64_t(P->n) - 6); }
  std::vector<Tet> tets() const;  // sorted
  bool has_tet(const Tet& t) const;

  // The flips (each must be a current candidate).
  void flip23(const Cand23& c);
  void flip32(const Cand32& c);
  void flip22(const CandN& c);
  void flip44(const CandN& c);

  // Replace tets (old present, the result a tetrahedralization) and re-examine
  // every face and edge whose incidence changed.
  void replace(const std::vector<Tet>& old_tets, const std::vector<Tet>& new_tets);

  // Candidate codes from scratch, sorted: the reference for the incremental sets.
  struct Codes {
    std::vector<uint64_t> c23, c32, c22, c44;
  };
  Codes recompute() const;

  // Statistics: how often an edge's link had to be found by a scan (should stay 0).
  uint64_t link_scans = 0;

 private:
  // Incidence.
  void add_tet(const Tet& t);
  void remove_tet(const Tet& t);
  void edge_dec(int u, int w, int32_t by = 1);
  void face_erase(uint64_t code);

  // Candidates.
  void build_candidates();
  void check_face(int a, int b, int c);             // sorted
  void check_face_at(FaceRec* f, uint64_t fc, int a, int b, int c);  // the same on its record (from find_mut)
  // A 2-3 (to_de) or 3-2 flip's six outer faces: new apexes, then check_face.
  void reapex_outer(const int abc[3], int d, int e, bool to_de);
  void check_edge(int u, int w, int x0);           // u < w; x0: a link vertex of uw
  void check_neutral(int u, int w, int x0);
  EdgeRec* edge_inc_ref(int u, int w, int32_t by = 1);
  void c23_put(uint64_t code, const Cand23& c);
  void c23_drop(uint64_t code);
  void c32_put(uint64_t code, const Cand32& c);
  void c32_drop(uint64_t code);
  void cn_put(uint64_t code, bool diagonal, const CandN& c);
  void cn_drop(uint64_t code, bool diagonal);

 public:
  // Legality from the current incidence (the definitions; also used by tests).
  // Faces come as sorted corners, edges as u < w, with one link vertex x0.
  bool legal23(int a, int b, int c, Cand23* out) const;
  bool legal32(int u, int w, int x0, Cand32* out) const;
  bool split22(int u, int w, int x0, CandN* out) const;
  bool split44(int u, int w, int x0, CandN* out) const;
  // The link of edge uw in cyclic (internal) or path (boundary) order, walked
  // from link vertex x0; returns its size, or -1 when it exceeds `maxk`.
  int link(int u, int w, int x0, int* out, int maxk) const;
  int link_vertex(uint64_t ec) const;  // the least vertex of the edge's link, -1 if none (up to n probes: for rare cases)

 private:
  // The same tests on a record already found (its code and corners given).
  bool legal23_at(const FaceRec& f, uint64_t fc, int a, int b, int c, Cand23& out) const;
  bool legal32_at(const EdgeRec& e, uint64_t ec, int u, int w, int x0, Cand32& out) const;
};

uint64_t tet_hash(int n, const Tet& t);
// The XOR of tet_hash over the five tets on five points: what a 2-3 or 3-2 flip on
// them does to zkey (the two tets on one side and the three on the other).
uint64_t five_key(int n, int a, int b, int c, int d, int e);
Tet sort4(int a, int b, int c, int d);

}  // namespace mintet

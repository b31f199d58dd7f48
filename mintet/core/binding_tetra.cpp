// The random generator, compiled chromosomes (Tetra) with their flips, and crossover.
#include <nanobind/stl/array.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>

#include <array>
#include <memory>
#include <string>

#include "binding.hpp"
#include "crossover.hpp"
#include "mutation.hpp"
#include "rng.hpp"

namespace mintet::binding {

using namespace nb::literals;

namespace {

template <class C>
nb::ndarray<nb::numpy, uint64_t> codes(const CowVec<C>& set) {
  std::vector<uint64_t> out;
  out.reserve(set.size());
  for (size_t i = 0; i < set.size(); ++i) out.push_back(set[i].code);
  return to_numpy(std::move(out), {set.size()});
}

template <class C, class F>
void flip_by_code(const CowVec<C>& set, uint64_t code, F flip, const char* what) {
  for (size_t i = 0; i < set.size(); ++i)
    if (set[i].code == code) {
      C copy = set[i];
      flip(copy);
      return;
    }
  throw std::invalid_argument(std::string("not a legal ") + what + " flip of this tetrahedralization");
}

}  // namespace

void bind_tetra(nb::module_& m) {
  m.attr("P_NEUTRAL") = kPNeutral;
  m.attr("REGION_LIMIT") = kRegionLimit;

  nb::class_<Rng>(m, "Rng", "xoshiro256**, seeded with four 64-bit words.")
      .def("__init__", [](Rng* self, std::array<uint64_t, 4> w) { new (self) Rng(w[0], w[1], w[2], w[3]); }, "words"_a)
      .def("random", &Rng::random, "Uniform in [0, 1), 53 random bits.")
      .def("below", &Rng::below, "k"_a, "Uniform integer in [0, k) for k >= 1: floor(u k).")
      .def("copy", [](const Rng& r) { return Rng(r); }, "A generator in the same state.");

  nb::class_<Tetra>(m, "Tetra", "A tetrahedralization of one Problem's points with incremental flip candidates.")
      .def("__init__",
           [](Tetra* self, std::shared_ptr<Problem> p, TetArray tets) { new (self) Tetra(p, tets_from(tets)); },
           "problem"_a, "tets"_a)
      .def("copy", [](const Tetra& t) { return std::make_shared<Tetra>(t); })
      .def("tet_array", [](const Tetra& t) { return tets_array(t.tets()); }, "The tets as a sorted (t, 4) int64 array.")
      .def_prop_ro("problem", [](const Tetra& t) { return std::const_pointer_cast<Problem>(t.P); })
      .def_ro("tetrahedra", &Tetra::ntets)
      .def_prop_ro("internal_edges", &Tetra::internal_edges)
      .def_ro("zkey", &Tetra::zkey, "XOR fingerprint of the tet set.")
      .def_ro("link_scans", &Tetra::link_scans, "How often an edge's link had to be found by a scan (should stay 0).")
      .def("degree", [](const Tetra& t) { return to_numpy(std::vector<int32_t>(t.degree), {t.degree.size()}); },
           "Vertex degrees in the edge graph.")
      .def("c23", [](const Tetra& t) { return codes(t.c23); }, "Face codes of the legal 2-3 flips (set order).")
      .def("c32", [](const Tetra& t) { return codes(t.c32); }, "Edge codes of the legal 3-2 flips (set order).")
      .def("c22", [](const Tetra& t) { return codes(t.c22); }, "Diagonal codes of the legal 2-2 flips (set order).")
      .def("c44", [](const Tetra& t) { return codes(t.c44); }, "Edge codes of the legal 4-4 flips (set order).")
      .def("recompute",
           [](const Tetra& t) {
             Tetra::Codes c = t.recompute();
             return nb::make_tuple(to_numpy(c.c23, {c.c23.size()}), to_numpy(c.c32, {c.c32.size()}),
                                   to_numpy(c.c22, {c.c22.size()}), to_numpy(c.c44, {c.c44.size()}));
           },
           "Candidate codes (c23, c32, c22, c44) from scratch, sorted.")
      .def("faces",
           [](const Tetra& t) {
             std::vector<uint64_t> k;
             std::vector<int32_t> a0, a1;
             t.faces.each([&](uint64_t key, const FaceRec& f) {
               k.push_back(key);
               a0.push_back(f.a0);
               a1.push_back(f.a1);
             });
             size_t n = k.size();
             return nb::make_tuple(to_numpy(std::move(k), {n}), to_numpy(std::move(a0), {n}), to_numpy(std::move(a1), {n}));
           },
           "(face codes, apex 0, apex 1 or -1), in table order.")
      .def("edges",
           [](const Tetra& t) {
             std::vector<uint64_t> k;
             std::vector<int32_t> cnt;
             t.edges.each([&](uint64_t key, const EdgeRec& e) {
               k.push_back(key);
               cnt.push_back(e.count);
             });
             size_t n = k.size();
             return nb::make_tuple(to_numpy(std::move(k), {n}), to_numpy(std::move(cnt), {n}));
           },
           "(edge codes, link sizes), in table order.")
      .def("flip23", [](Tetra& t, uint64_t code) { flip_by_code(t.c23, code, [&](Cand23& c) { t.flip23(c); }, "2-3"); },
           "code"_a)
      .def("flip32", [](Tetra& t, uint64_t code) { flip_by_code(t.c32, code, [&](Cand32& c) { t.flip32(c); }, "3-2"); },
           "code"_a)
      .def("flip22", [](Tetra& t, uint64_t code) { flip_by_code(t.c22, code, [&](CandN& c) { t.flip22(c); }, "2-2"); },
           "code"_a)
      .def("flip44", [](Tetra& t, uint64_t code) { flip_by_code(t.c44, code, [&](CandN& c) { t.flip44(c); }, "4-4"); },
           "code"_a)
      .def("mutate", [](Tetra& t, Rng& rng, double p32, bool ranking) { return int(mutate(t, rng, p32, ranking)); },
           "rng"_a, "p32"_a = 0.5, "ranking"_a = false, "One flip; returns 23, 32, 22, 44 or 0 (none legal).")
      .def("walk",
           [](Tetra& t, Rng& rng, int64_t steps, double p32, bool ranking) {
             int64_t made = 0;
             for (int64_t i = 0; i < steps; ++i) made += mutate(t, rng, p32, ranking) != kNone;
             return made;
           },
           "rng"_a, "steps"_a, "p32"_a = 0.5, "ranking"_a = false,
           "`steps` mutations in a row (no Python in between); returns how many flipped.")
      .def("choose_ranked",
           [](const Tetra& t, int kind, Rng& rng) {
             if (kind != 23 && kind != 32) throw std::invalid_argument("kind must be 23 or 32");
             if (kind == 23 ? t.c23.empty() : t.c32.empty()) throw std::invalid_argument("no candidate of that kind");
             size_t i = choose_ranked(t, kind, rng);
             return kind == 23 ? t.c23[i].code : t.c32[i].code;
           },
           "kind"_a, "rng"_a, "The degree-ranked candidate's code (23: a face, 32: an edge).")
      .def("memory",
           [](const Tetra& t) {
             return t.faces.bytes() + t.edges.bytes() + t.degree.capacity() * sizeof(int32_t) + t.c23.bytes() +
                    t.c32.bytes() + t.c22.bytes() + t.c44.bytes();
           },
           "Bytes of this chromosome's tables (chunks shared with copies counted in full).");

  m.def("crossover",
        [](std::shared_ptr<Tetra> a, std::shared_ptr<Tetra> b, Rng& rng, int limit) {
          if (a->P != b->P) throw std::invalid_argument("parents of different problems");
          Crossed x = crossover(a, b, rng, limit);
          if (!x.effective) return nb::make_tuple(plain_clone(*a, nullptr), plain_clone(*b, nullptr), false);
          return nb::make_tuple(x.child1, x.child2, x.effective);
        },
        "t1"_a, "t2"_a, "rng"_a, "limit"_a = kRegionLimit, "SUB crossover: (child 1, child 2, effective).");
  m.def("component",
        [](const Tetra& a, const Tetra& b, TetArray seeds, int limit) -> nb::object {
          Region r = component(a, b, tets_from(seeds), limit);
          if (r.too_large) return nb::none();
          return nb::make_tuple(tets_array(r.c1), tets_array(r.c2));
        },
        "t1"_a, "t2"_a, "seeds"_a, "limit"_a = -1, "The crossover regions (C1, C2), or None past the limit.");
}

}  // namespace mintet::binding

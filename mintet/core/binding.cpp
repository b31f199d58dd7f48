// The one binding file: Python objects end here; the core sees plain vectors.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <stdexcept>

#include "crossover.hpp"
#include "initial.hpp"
#include "predicates.hpp"
#include "problem.hpp"
#include "rng.hpp"
#include "search.hpp"
#include "tetra.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace mintet;

namespace {

using Points = nb::ndarray<const double, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using TetArray = nb::ndarray<const int64_t, nb::shape<-1, 4>, nb::c_contig, nb::device::cpu>;

template <class T>
nb::ndarray<nb::numpy, T> to_numpy(std::vector<T> v, std::initializer_list<size_t> shape) {
  auto* heap = new std::vector<T>(std::move(v));
  nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  return nb::ndarray<nb::numpy, T>(heap->data(), shape, owner);
}

nb::ndarray<nb::numpy, int64_t> tets_array(const std::vector<Tet>& tets) {
  std::vector<int64_t> flat;
  flat.reserve(4 * tets.size());
  for (const Tet& t : tets)
    for (int v : t) flat.push_back(v);
  return to_numpy(std::move(flat), {tets.size(), 4});
}

std::vector<Tet> tets_from(TetArray a) {
  std::vector<Tet> out(a.shape(0));
  const int64_t* p = a.data();
  for (size_t i = 0; i < out.size(); ++i)
    for (int k = 0; k < 4; ++k) {
      int64_t v = p[4 * i + k];
      if (v < 0 || v > INT32_MAX) throw std::invalid_argument("a tet refers to a point index outside 0..n-1");
      out[i][size_t(k)] = int(v);
    }
  return out;
}

nb::dict stats_dict(const GenStats& s) {
  nb::dict d;
  d["generation"] = s.generation;
  d["best"] = s.best;
  d["mean"] = s.mean;
  d["worst"] = s.worst;
  d["distinct"] = s.distinct;
  d["flips_23"] = s.flips_23;
  d["flips_32"] = s.flips_32;
  d["crossovers"] = s.crossovers;
  d["crossover_attempts"] = s.crossover_attempts;
  return d;
}

template <class C>
nb::ndarray<nb::numpy, uint64_t> codes(const CowVec<C>& set) {
  std::vector<uint64_t> out;
  out.reserve(set.size());
  for (size_t i = 0; i < set.size(); ++i) out.push_back(set[i].code);
  return to_numpy(std::move(out), {set.size()});
}

template <class C, class F>
void flip_by_code(Tetra& t, const CowVec<C>& set, uint64_t code, F flip, const char* what) {
  for (size_t i = 0; i < set.size(); ++i)
    if (set[i].code == code) {
      C copy = set[i];
      flip(copy);
      return;
    }
  throw std::invalid_argument(std::string("not a legal ") + what + " flip of this tetrahedralization");
}

Rng make_rng(const std::array<uint64_t, 4>& w) { return Rng(w[0], w[1], w[2], w[3]); }

}  // namespace

void bind_pricing(nb::module_& m);  // binding_pricing.cpp

NB_MODULE(_core, m) {
  // Problems live in caches (functools, problem.__dict__) until the interpreter exits.
  nb::set_leak_warnings(false);
  m.doc() = "mintet's compiled core: exact orientation, tetrahedralizations with incremental flips, "
            "crossover, the GA population and local search (see mintet/core/*.hpp)";

  m.def("orient_filtered", [](std::array<double, 3> a, std::array<double, 3> b, std::array<double, 3> c,
                              std::array<double, 3> d) { return orient_filtered(a.data(), b.data(), c.data(), d.data()); },
        "Sign of det[b-a, c-a, d-a] when the float filter certifies it, else 0.");
  m.def("orient_exact", [](std::array<double, 3> a, std::array<double, 3> b, std::array<double, 3> c,
                           std::array<double, 3> d) { return orient_exact(a.data(), b.data(), c.data(), d.data()); },
        "Exact sign of det[b-a, c-a, d-a] (big-integer arithmetic).");
  bind_pricing(m);

  nb::class_<Problem>(m, "Problem")
      .def("__init__",
           [](Problem* self, Points pts, std::vector<uint64_t> hull_edges, std::vector<uint64_t> diagonals,
              std::vector<std::vector<int>> polygons, bool degenerate) {
             std::vector<double> xyz(pts.data(), pts.data() + 3 * pts.shape(0));
             new (self) Problem(std::move(xyz), hull_edges, diagonals, polygons, degenerate);
           },
           "points"_a, "hull_edges"_a, "diagonals"_a, "polygons"_a, "degenerate"_a)
      .def_ro("n", &Problem::n)
      .def_ro("degenerate", &Problem::degenerate)
      .def_prop_ro("exact_calls", &Problem::exact_calls)
      .def("has_coplanar_quadruple", &Problem::has_coplanar_quadruple)
      .def("orient", &Problem::orient)
      .def("crosses", &Problem::crosses);

  nb::class_<Rng>(m, "Rng")
      .def("__init__", [](Rng* self, std::array<uint64_t, 4> w) { new (self) Rng(make_rng(w)); }, "words"_a)
      .def("random", &Rng::random)
      .def("below", &Rng::below)
      .def("copy", [](const Rng& r) { return Rng(r); });

  nb::class_<Tetra>(m, "Tetra")
      .def("__init__",
           [](Tetra* self, std::shared_ptr<Problem> p, TetArray tets) { new (self) Tetra(p, tets_from(tets)); },
           "problem"_a, "tets"_a)
      .def("copy", [](const Tetra& t) { return std::make_shared<Tetra>(t); })
      .def("tet_array", [](const Tetra& t) { return tets_array(t.tets()); }, "The tets as a sorted (t, 4) int64 array.")
      .def_ro("tetrahedra", &Tetra::ntets)
      .def_prop_ro("internal_edges", &Tetra::internal_edges)
      .def_ro("zkey", &Tetra::zkey)
      .def_ro("link_scans", &Tetra::link_scans)
      .def("degree", [](const Tetra& t) { return to_numpy(std::vector<int32_t>(t.degree), {t.degree.size()}); })
      .def("c23", [](const Tetra& t) { return codes(t.c23); }, "Face codes of the legal 2-3 flips (set order).")
      .def("c32", [](const Tetra& t) { return codes(t.c32); }, "Edge codes of the legal 3-2 flips (set order).")
      .def("c22", [](const Tetra& t) { return codes(t.c22); })
      .def("c44", [](const Tetra& t) { return codes(t.c44); })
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
             size_t m = k.size();
             return nb::make_tuple(to_numpy(std::move(k), {m}), to_numpy(std::move(a0), {m}), to_numpy(std::move(a1), {m}));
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
             size_t m = k.size();
             return nb::make_tuple(to_numpy(std::move(k), {m}), to_numpy(std::move(cnt), {m}));
           },
           "(edge codes, link sizes), in table order.")
      .def("flip23", [](Tetra& t, uint64_t code) { flip_by_code(t, t.c23, code, [&](Cand23& c) { t.flip23(c); }, "2-3"); })
      .def("flip32", [](Tetra& t, uint64_t code) { flip_by_code(t, t.c32, code, [&](Cand32& c) { t.flip32(c); }, "3-2"); })
      .def("flip22", [](Tetra& t, uint64_t code) { flip_by_code(t, t.c22, code, [&](CandN& c) { t.flip22(c); }, "2-2"); })
      .def("flip44", [](Tetra& t, uint64_t code) { flip_by_code(t, t.c44, code, [&](CandN& c) { t.flip44(c); }, "4-4"); })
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
      .def("choose_ranked", [](const Tetra& t, int kind, Rng& rng) {
             if (kind == 23 ? t.c23.empty() : t.c32.empty()) throw std::invalid_argument("no candidate of that kind");
             size_t i = choose_ranked(t, kind, rng);
             return kind == 23 ? t.c23[i].code : t.c32[i].code;
           })
      .def("memory", [](const Tetra& t) {
             return t.faces.bytes() + t.edges.bytes() + t.degree.capacity() * sizeof(int32_t) + t.c23.bytes() + t.c32.bytes() +
                    t.c22.bytes() + t.c44.bytes();
           }, "Bytes of this chromosome's tables (chunks shared with copies counted in full).");

  m.def("placing",
        [](const Problem& p, nb::ndarray<const int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu> order) {
          std::vector<int> o(order.data(), order.data() + order.shape(0));
          return tets_array(placing(p, o));
        },
        "problem"_a, "order"_a, "The placing triangulation's tets for the insertion order (sorted rows, in creation order).");

  m.def("crossover",
        [](std::shared_ptr<Tetra> a, std::shared_ptr<Tetra> b, Rng& rng, int limit) {
          if (a->P != b->P) throw std::invalid_argument("parents of different problems");
          Crossed x = crossover(a, b, rng, limit);
          return nb::make_tuple(x.child1, x.child2, x.effective);
        },
        "t1"_a, "t2"_a, "rng"_a, "limit"_a = kRegionLimit);
  m.def("component",
        [](const Tetra& a, const Tetra& b, TetArray seeds, int limit) -> nb::object {
          Region r = component(a, b, tets_from(seeds), limit);
          if (r.too_large) return nb::none();
          return nb::make_tuple(tets_array(r.c1), tets_array(r.c2));
        },
        "t1"_a, "t2"_a, "seeds"_a, "limit"_a = -1, "The crossover regions (C1, C2), or None past the limit.");

  nb::class_<Population>(m, "Population")
      .def("__init__",
           [](Population* self, std::vector<std::shared_ptr<Tetra>> members, int elitism, double crossover_rate,
              double mutation_rate, double flip_rate, bool ranking, int region_limit, int64_t target, const Rng& rng) {
             if (members.empty()) throw std::invalid_argument("a population needs at least one member");
             GAParams p{elitism, crossover_rate, mutation_rate, flip_rate, ranking, region_limit, target};
             new (self) Population(std::move(members), p, rng);
           },
           "members"_a, "elitism"_a, "crossover_rate"_a, "mutation_rate"_a, "flip_rate"_a, "ranking"_a,
           "region_limit"_a, "target"_a, "rng"_a)
      .def("step", [](Population& p) { return stats_dict(p.step()); })
      .def("memetic_step",
           [](Population& p, int64_t improve, double t_hot, double t_cold, double crossover_rate, int restart,
              double restart_hot) {
             if (!(t_hot > 0) || !(t_cold > 0) || !(restart_hot > 0))
               throw std::invalid_argument("temperatures must be positive");
             MemeticParams mp{improve, t_hot, t_cold, crossover_rate, restart, restart_hot};
             return stats_dict(memetic_step(p, mp));
           },
           "improve"_a, "t_hot"_a, "t_cold"_a, "crossover_rate"_a, "restart"_a, "restart_hot"_a)
      .def("improve_all",
           [](Population& p, int64_t steps, double t0, double t1) {
             // Anneal every member once (an initial population of local optima).
             for (size_t i = 0; i < p.members.size(); ++i) {
               AnnealResult r = anneal(p.clone(*p.members[i]), p.rng, steps, t0, t1, p.params.target);
               p.set_member(i, r.best);
             }
             p.note_best_public();
           },
           "steps"_a, "t0"_a, "t1"_a)
      .def_ro("restarts", &Population::restarts)
      .def("stats", [](const Population& p) { return stats_dict(p.stats()); })
      .def("ranking", &Population::ranking)
      .def("emigrants", &Population::emigrants)
      .def("immigrate", &Population::immigrate)
      .def("done", &Population::done)
      .def_ro("members", &Population::members)
      .def_ro("fit", &Population::fit)
      .def_ro("generation", &Population::generation)
      .def_ro("best_ever", &Population::best_ever)
      .def_ro("best_generation", &Population::best_generation)
      .def_ro("migrants_in", &Population::migrants_in);

  m.def("anneal",
        [](const Tetra& start, Rng& rng, int64_t steps, double t0, double t1, int64_t target) {
          if (!(t0 > 0) || !(t1 > 0)) throw std::invalid_argument("temperatures must be positive");
          AnnealResult r = anneal(std::make_shared<Tetra>(start), rng, steps, t0, t1, target);
          return nb::make_tuple(r.best, r.best_at, r.steps);
        },
        "start"_a, "rng"_a, "steps"_a, "t0"_a, "t1"_a, "target"_a = 0,
        "Simulated annealing (rejection-free) from a copy of start: (best, step it was reached, steps made).");

  m.def("local_search",
        [](const Tetra& start, Rng& rng, int64_t flips, int kick, int restart, int block, int64_t target) {
          LocalSearchResult r = local_search(start, rng, flips, kick, restart, block, target);
          std::vector<int64_t> h;
          for (const SearchRow& s : r.history)
            for (int64_t v : {s.generation, s.best, s.current, s.flips_23, s.flips_32}) h.push_back(v);
          size_t k = r.history.size();
          return nb::make_tuple(r.best, r.best_at, r.flips, to_numpy(std::move(h), {k, 5}));
        },
        "start"_a, "rng"_a, "flips"_a, "kick"_a = 2, "restart"_a = 20, "block"_a = 35, "target"_a = 0,
        "Descent with tabu kicks: (best, best_at, flips done, history rows (block, best, current, 2-3, 3-2)).");
}

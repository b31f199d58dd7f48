// Populations and the search algorithms, pagmo style: an algorithm object holds one
// parameter struct (bound field by field) and evolves a population.
#include <nanobind/stl/function.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "anneal.hpp"
#include "binding.hpp"
#include "ga.hpp"
#include "localsearch.hpp"
#include "memetic.hpp"

namespace mintet::binding {

using namespace nb::literals;

namespace {

// A Python callable as an observer: it gets each row (a dict); a true result stops the run.
// The searches run without the GIL (see `released`), so the observer takes it back for each
// row; it holds a plain handle, which the caller's argument keeps alive for the call, so that
// copying the std::function without the GIL touches no reference count.
Observer observer(nb::handle callback) {
  if (callback.is_none()) return {};
  return [f = callback](const GenStats& s) {
    nb::gil_scoped_acquire gil;
    nb::object r = f(stats_dict(s));
    const int stop = PyObject_IsTrue(r.ptr());
    if (stop < 0) throw nb::python_error();
    return stop == 1;
  };
}

// A search's work without the GIL: other Python threads (the suite runner's local lane, a
// library user's thread pool) run meanwhile.  The algorithm and population are C++ objects the
// caller holds; sharing one population between threads at once is the caller's error.
template <class F>
auto released(F&& work) {
  nb::gil_scoped_release nogil;
  return work();
}

// A chromosome from Python is copied into a pointer the core owns, one copy per
// distinct object: nanobind gives every conversion of a Python object its own
// control block, so a use count would not show the other holders, and a
// population recycles the storage of retired members nobody else holds.
std::vector<TetraPtr> owned(const std::vector<TetraPtr>& members) {
  std::unordered_map<const Tetra*, TetraPtr> copies;
  std::vector<TetraPtr> out;
  out.reserve(members.size());
  for (const TetraPtr& t : members) {
    if (!t) throw std::invalid_argument("a member is None");
    TetraPtr& c = copies[t.get()];
    if (!c) c = std::make_shared<Tetra>(*t);
    out.push_back(c);
  }
  return out;
}

nb::list rows_list(const std::vector<GenStats>& rows) {
  nb::list out;
  for (const GenStats& s : rows) out.append(stats_dict(s));
  return out;
}

}  // namespace

void bind_search(nb::module_& m) {
  nb::class_<Population>(m, "Population", "Members, their fitness, the generator, the best ever and the counters.")
      .def("__init__",
           [](Population* self, const std::vector<TetraPtr>& members, const Rng& rng) {
             new (self) Population(owned(members), rng);
           },
           "members"_a, "rng"_a, "Copies of the members (one per distinct object) and a generator.")
      .def("__len__", &Population::size)
      .def_prop_ro("members", [](const Population& p) { return p.members(); }, "Every member (a list of chromosomes).")
      .def_ro("fit", &Population::fit, "Internal edges of each member.")
      .def_rw("rng", &Population::rng)
      .def_ro("generation", &Population::generation)
      .def_ro("best_ever", &Population::best_ever)
      .def_ro("best_generation", &Population::best_generation)
      .def_rw("migrants_in", &Population::migrants_in)
      .def_ro("stale", &Population::stale)
      .def_ro("idle", &Population::idle)
      .def_ro("restarts", &Population::restarts)
      .def("stats", [](const Population& p) { return stats_dict(p.stats()); }, "The row of the population now.")
      .def("ranking", [](const Population& p) { return p.ranking(); }, "Member indices from best to worst, ties by index.")
      .def("set_member", [](Population& p, size_t i, const TetraPtr& t) { p.set_member(i, owned({t})[0]); },
           "i"_a, "member"_a, "Put a copy of a chromosome in place i (best_ever follows at note_best).")
      .def("note_best", &Population::note_best, "best_ever <- the best member, if strictly better.");

  nb::class_<GAParams>(m, "GAParams", "The paper's GA settings (ga.hpp); negative sizes: the defaults for n points.")
      .def(nb::init<>())
      .def_rw("generations", &GAParams::generations)
      .def_rw("population", &GAParams::population)
      .def_rw("elitism", &GAParams::elitism)
      .def_rw("crossover_rate", &GAParams::crossover_rate)
      .def_rw("mutation_rate", &GAParams::mutation_rate)
      .def_rw("flip_rate", &GAParams::flip_rate)
      .def_rw("ranking", &GAParams::ranking)
      .def_rw("region_limit", &GAParams::region_limit)
      .def_rw("target", &GAParams::target)
      .def("for_n", &GAParams::for_n, "n"_a, "A copy with the size-dependent defaults filled in for n points.");

  nb::class_<GA>(m, "GA", "The genetic algorithm of Chen, Hsieh and Wang.")
      .def(nb::init<const GAParams&>(), "params"_a = GAParams())
      .def_rw("params", &GA::params)
      .def("step", [](const GA& a, Population& p) { return stats_dict(released([&] { return a.step(p); })); },
           "pop"_a, "One generation; its row.")
      .def("evolve",
           [](const GA& a, Population& p, int64_t generations, nb::handle callback) {
             const Observer obs = observer(callback);
             return rows_list(released([&] { return a.evolve(p, generations, obs); }));
           },
           "pop"_a, "generations"_a = -1, "callback"_a = nb::none(),
           "Up to `generations` generations (-1: to the budget), stopping at the target or when callback(row) "
           "returns true; their rows.")
      .def("done", &GA::done, "pop"_a, "Has the population's best reached the target?");

  nb::class_<AnnealParams>(m, "AnnealParams", "A simulated anneal's length, temperatures and target (anneal.hpp).")
      .def(nb::init<>())
      .def_rw("steps", &AnnealParams::steps)
      .def_rw("t_hot", &AnnealParams::t_hot)
      .def_rw("t_cold", &AnnealParams::t_cold)
      .def_rw("target", &AnnealParams::target)
      .def_rw("deadline", &AnnealParams::deadline);

  nb::class_<Anneal>(m, "Anneal", "Rejection-free simulated annealing on the internal-edge count.")
      .def(nb::init<const AnnealParams&>(), "params"_a)
      .def_rw("params", &Anneal::params)
      .def("walk",
           [](const Anneal& a, const Tetra& start, Rng& rng) {
             AnnealResult r = released([&] { return a.walk(std::make_shared<Tetra>(start), rng); });
             return nb::make_tuple(r.best, r.best_at, r.steps);
           },
           "start"_a, "rng"_a, "One chain from a copy of start: (best, step it was reached, steps made).")
      .def("chain",
           [](const Anneal& a, Tetra& state, Rng& rng) {
             // The chain walks `state` itself (a pointer that does not own it), so that the
             // caller can go on with other temperatures: an anneal cut into pieces, as a
             // time budget needs (mintet.anytime).  The best is returned as its own copy:
             // when the end state is the best, the walk returns `state`.
             TetraPtr cur(&state, [](Tetra*) {});
             AnnealResult r = released([&] { return a.walk(cur, rng); });
             TetraPtr best = r.best == cur ? std::make_shared<Tetra>(state) : r.best;
             return nb::make_tuple(best, r.best_at, r.steps);
           },
           "state"_a, "rng"_a,
           "Walk state in place for params.steps steps: (a copy of the best seen, step it was reached, steps made).")
      .def("evolve", [](const Anneal& a, Population& p) { return stats_dict(released([&] { return a.evolve(p); })); },
           "pop"_a,
           "Anneal every member once; the row after.");

  nb::class_<MemeticParams>(m, "MemeticParams", "The memetic algorithm's settings (memetic.hpp).")
      .def(nb::init<>())
      .def_rw("population", &MemeticParams::population)
      .def_rw("generations", &MemeticParams::generations)
      .def_rw("improve", &MemeticParams::improve)
      .def_rw("t_hot", &MemeticParams::t_hot)
      .def_rw("t_cold", &MemeticParams::t_cold)
      .def_rw("crossover_rate", &MemeticParams::crossover_rate)
      .def_rw("restart", &MemeticParams::restart)
      .def_rw("restart_hot", &MemeticParams::restart_hot)
      .def_rw("patience", &MemeticParams::patience)
      .def_rw("region_limit", &MemeticParams::region_limit)
      .def_rw("target", &MemeticParams::target)
      .def_rw("deadline", &MemeticParams::deadline)
      .def("for_n", &MemeticParams::for_n, "n"_a, "A copy with the size-dependent default filled in for n points.");

  nb::class_<Memetic>(m, "Memetic", "Annealed local optima, recombined by SUB crossover.")
      .def(nb::init<const MemeticParams&>(), "params"_a = MemeticParams())
      .def_rw("params", &Memetic::params)
      .def("initialize", [](const Memetic& a, Population& p) { released([&] { a.initialize(p); }); }, "pop"_a,
           "Anneal every member once (before the first generation).")
      .def("step", [](const Memetic& a, Population& p) { return stats_dict(released([&] { return a.step(p); })); },
           "pop"_a,
           "One generation; its row.")
      .def("evolve",
           [](const Memetic& a, Population& p, int64_t generations, nb::handle callback) {
             const Observer obs = observer(callback);
             return rows_list(released([&] { return a.evolve(p, generations, obs); }));
           },
           "pop"_a, "generations"_a = -1, "callback"_a = nb::none(),
           "Up to `generations` generations (-1: to the budget), stopping at the target, on convergence or when "
           "callback(row) returns true; their rows.")
      .def("done", &Memetic::done, "pop"_a, "Has the population's best reached the target?")
      .def("converged", &Memetic::converged, "pop"_a, "No new best for `patience` generations?");

  nb::class_<LocalSearchParams>(m, "LocalSearchParams", "The flip budget and the kicks of the local search.")
      .def(nb::init<>())
      .def_rw("flips", &LocalSearchParams::flips)
      .def_rw("kick", &LocalSearchParams::kick)
      .def_rw("restart", &LocalSearchParams::restart)
      .def_rw("block", &LocalSearchParams::block)
      .def_rw("target", &LocalSearchParams::target);

  nb::class_<LocalSearch>(m, "LocalSearch", "Descent by 3-2 flips with tabu kicks of 2-3 flips.")
      .def(nb::init<const LocalSearchParams&>(), "params"_a = LocalSearchParams())
      .def_rw("params", &LocalSearch::params)
      .def("evolve",
           [](const LocalSearch& a, Population& p, nb::handle callback) {
             const Observer obs = observer(callback);
             return rows_list(released([&] { return a.evolve(p, obs); }));
           },
           "pop"_a, "callback"_a = nb::none(),
           "Walk from member 0 for the flip budget; one row per block (callback(row) returning true stops).");
}

}  // namespace mintet::binding

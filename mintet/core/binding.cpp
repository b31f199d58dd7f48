// The module mintet._core: each binding file registers its part.
#include "binding.hpp"

NB_MODULE(_core, m) {
  // Problems live in caches (functools, problem.__dict__) until the interpreter exits.
  nanobind::set_leak_warnings(false);
  m.doc() = "mintet's compiled core: exact orientation, tetrahedralizations with incremental flips, "
            "crossover, populations and the search algorithms (GA, Memetic, Anneal, LocalSearch)";
  mintet::binding::bind_geometry(m);
  mintet::binding::bind_tetra(m);
  mintet::binding::bind_search(m);
}

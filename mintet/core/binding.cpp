// The module mintet._core: each binding file registers its part.
#include "binding.hpp"

void bind_pricing(nanobind::module_& m);  // binding_pricing.cpp

NB_MODULE(_core, m) {
  // Problems live in caches (functools, problem.__dict__) until the interpreter exits.
  nanobind::set_leak_warnings(false);
  m.doc() = "mintet's compiled core: exact orientation, tetrahedralizations with incremental flips, "
            "crossover, populations, the search algorithms (GA, Memetic, Anneal, LocalSearch) and LP pricing";
  mintet::binding::bind_geometry(m);
  bind_pricing(m);
  mintet::binding::bind_tetra(m);
  mintet::binding::bind_search(m);
}

// Exact orientation, the compiled Problem and the placing triangulation.
#include <nanobind/stl/array.h>
#include <nanobind/stl/vector.h>

#include <array>

#include "binding.hpp"
#include "initial.hpp"
#include "predicates.hpp"
#include "problem.hpp"

namespace mintet::binding {

using namespace nb::literals;

void bind_geometry(nb::module_& m) {
  using P3 = std::array<double, 3>;
  m.def("orient_filtered", [](P3 a, P3 b, P3 c, P3 d) { return orient_filtered(a.data(), b.data(), c.data(), d.data()); },
        "a"_a, "b"_a, "c"_a, "d"_a, "Sign of det[b-a, c-a, d-a] when the float filter certifies it, else 0.");
  m.def("orient_exact", [](P3 a, P3 b, P3 c, P3 d) { return orient_exact(a.data(), b.data(), c.data(), d.data()); },
        "a"_a, "b"_a, "c"_a, "d"_a, "Exact sign of det[b-a, c-a, d-a] (big-integer arithmetic).");

  nb::class_<Problem>(m, "Problem", "One point set in convex position and what every tetrahedralization of it shares.")
      .def("__init__",
           [](Problem* self, Points pts, std::vector<uint64_t> hull_edges, std::vector<uint64_t> diagonals,
              std::vector<std::vector<int>> polygons, bool degenerate) {
             std::vector<double> xyz(pts.data(), pts.data() + 3 * pts.shape(0));
             new (self) Problem(std::move(xyz), hull_edges, diagonals, polygons, degenerate);
           },
           "points"_a, "hull_edges"_a, "diagonals"_a, "polygons"_a, "degenerate"_a)
      .def_ro("n", &Problem::n)
      .def_ro("degenerate", &Problem::degenerate)
      .def_prop_ro("points", [](const Problem& p) { return to_numpy(std::vector<double>(p.xyz), {size_t(p.n), 3}); },
                   nb::rv_policy::move, "The coordinates, an (n, 3) float64 array (a copy).")
      .def_prop_ro("exact_calls", &Problem::exact_calls)
      .def("has_coplanar_quadruple", &Problem::has_coplanar_quadruple, "Are some four of the points coplanar (exact)?")
      .def("orient", &Problem::orient, "a"_a, "b"_a, "c"_a, "d"_a, "Exact orientation sign of four point indices.")
      .def("crosses", &Problem::crosses, "a"_a, "b"_a, "c"_a, "d"_a, "e"_a,
           "Does segment de cross the interior of triangle abc?");

  m.def("placing",
        [](const Problem& p, nb::ndarray<const int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu> order) {
          std::vector<int> o(order.data(), order.data() + order.shape(0));
          return tets_array(placing(p, o));
        },
        "problem"_a, "order"_a, "The placing triangulation's tets for the insertion order (sorted rows, in creation order).");
}

}  // namespace mintet::binding

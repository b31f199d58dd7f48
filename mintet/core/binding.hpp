// Shared pieces of the binding files: array conversions and the parts they register.
// Python objects end in the binding; the core sees plain vectors.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <initializer_list>
#include <stdexcept>
#include <vector>

#include "population.hpp"
#include "tetra.hpp"

namespace mintet::binding {

namespace nb = nanobind;

using Points = nb::ndarray<const double, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using TetArray = nb::ndarray<const int64_t, nb::shape<-1, 4>, nb::c_contig, nb::device::cpu>;

// A numpy array that owns the vector's storage.
template <class T>
nb::ndarray<nb::numpy, T> to_numpy(std::vector<T> v, std::initializer_list<size_t> shape) {
  auto* heap = new std::vector<T>(std::move(v));
  nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  return nb::ndarray<nb::numpy, T>(heap->data(), shape, owner);
}

inline nb::ndarray<nb::numpy, int64_t> tets_array(const std::vector<Tet>& tets) {
  std::vector<int64_t> flat;
  flat.reserve(4 * tets.size());
  for (const Tet& t : tets)
    for (int v : t) flat.push_back(v);
  return to_numpy(std::move(flat), {tets.size(), 4});
}

inline std::vector<Tet> tets_from(TetArray a) {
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

// A history row as the Python side reads it.
inline nb::dict stats_dict(const GenStats& s) {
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

void bind_geometry(nb::module_& m);  // orientation, Problem, placing
void bind_tetra(nb::module_& m);     // Rng, Tetra and its flips, crossover
void bind_search(nb::module_& m);    // Population and the algorithms with their parameter structs

}  // namespace mintet::binding

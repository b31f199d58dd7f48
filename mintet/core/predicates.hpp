// Exact orientation of four points: a floating-point filter with an exact fallback.
//
// orient(a, b, c, d) is the sign of det[b - a, c - a, d - a] (the convention of
// mintet/predicates.py).  The filter is Shewchuk's orient3d stage A: a float
// determinant and a rigorous bound on its rounding error; when the bound does
// not separate the value from zero the sign is recomputed exactly with integer
// arithmetic on the doubles' binary values.  No epsilon decides a sign.
#pragma once

#include <cstdint>

namespace mintet {

// det[a-d, b-d, c-d] = -det[b-a, c-a, d-a] in floating point, evaluated exactly as
// the filter below does (so the filter's error analysis covers it).
inline double orient_det(const double* a, const double* b, const double* c, const double* d) {
  const double adx = a[0] - d[0], ady = a[1] - d[1], adz = a[2] - d[2];
  const double bdx = b[0] - d[0], bdy = b[1] - d[1], bdz = b[2] - d[2];
  const double cdx = c[0] - d[0], cdy = c[1] - d[1], cdz = c[2] - d[2];
  return adx * (bdy * cdz - bdz * cdy) + bdx * (cdy * adz - cdz * ady) + cdx * (ady * bdz - adz * bdy);
}

// A bound valid for every quadruple of a point set whose coordinates span
// extents ex, ey, ez (max - min per axis, as computed): Shewchuk's stage-A bound
// times the largest permanent, 6 ex ey ez, with room for its own rounding.
// 0 (never certifies) when it could be invalidated by underflow, or is not finite.
double static_orient_bound(double ex, double ey, double ez);

// +1, -1, or 0 when the float evaluation does not certify the sign.
int orient_filtered(const double* a, const double* b, const double* c, const double* d);

// The exact sign, for any finite doubles (big-integer arithmetic).
int orient_exact(const double* a, const double* b, const double* c, const double* d);

// Filter first, exact when needed; `exact_used` (optional) is set when the fallback ran.
inline int orient(const double* a, const double* b, const double* c, const double* d, bool* exact_used = nullptr) {
  int s = orient_filtered(a, b, c, d);
  if (s != 0) return s;
  if (exact_used) *exact_used = true;
  return orient_exact(a, b, c, d);
}

}  // namespace mintet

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

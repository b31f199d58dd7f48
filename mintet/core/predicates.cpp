#include "predicates.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace mintet {

namespace {

constexpr double kEps = 1.1102230246251565e-16;  // 2^-53
// Shewchuk, "Adaptive precision floating-point arithmetic", orient3d stage A.
constexpr double kErrBoundA = (7.0 + 56.0 * kEps) * kEps;
// Below this permanent the stage-A bound may be invalidated by underflow.
constexpr double kTiny = 1e-280;

// Sign-magnitude integers of any size (32-bit limbs, little endian): only the
// exact fallback uses them, on the rare quadruples the filter cannot decide.
struct Big {
  int sign = 0;  // -1, 0, +1
  std::vector<uint32_t> mag;

  void trim() {
    while (!mag.empty() && mag.back() == 0) mag.pop_back();
    if (mag.empty()) sign = 0;
  }
};

int cmp_mag(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
  if (a.size() != b.size()) return a.size() < b.size() ? -1 : 1;
  for (size_t i = a.size(); i-- > 0;)
    if (a[i] != b[i]) return a[i] < b[i] ? -1 : 1;
  return 0;
}

std::vector<uint32_t> add_mag(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
  const std::vector<uint32_t>& x = a.size() >= b.size() ? a : b;
  const std::vector<uint32_t>& y = a.size() >= b.size() ? b : a;
  std::vector<uint32_t> out(x.size() + 1, 0);
  uint64_t carry = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    uint64_t s = uint64_t(x[i]) + (i < y.size() ? y[i] : 0) + carry;
    out[i] = uint32_t(s);
    carry = s >> 32;
  }
  out[x.size()] = uint32_t(carry);
  return out;
}

// |a| - |b| for |a| >= |b|.
std::vector<uint32_t> sub_mag(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
  std::vector<uint32_t> out(a.size(), 0);
  int64_t borrow = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    int64_t s = int64_t(a[i]) - (i < b.size() ? int64_t(b[i]) : 0) - borrow;
    borrow = s < 0;
    out[i] = uint32_t(s + (borrow ? (int64_t(1) << 32) : 0));
  }
  return out;
}

Big add(const Big& a, const Big& b) {
  if (a.sign == 0) return b;
  if (b.sign == 0) return a;
  Big r;
  if (a.sign == b.sign) {
    r.sign = a.sign;
    r.mag = add_mag(a.mag, b.mag);
  } else {
    int c = cmp_mag(a.mag, b.mag);
    if (c == 0) return Big{};
    r.sign = c > 0 ? a.sign : b.sign;
    r.mag = c > 0 ? sub_mag(a.mag, b.mag) : sub_mag(b.mag, a.mag);
  }
  r.trim();
  return r;
}

Big neg(Big a) {
  a.sign = -a.sign;
  return a;
}

Big sub(const Big& a, const Big& b) { return add(a, neg(b)); }

Big mul(const Big& a, const Big& b) {
  if (a.sign == 0 || b.sign == 0) return Big{};
  Big r;
  r.sign = a.sign * b.sign;
  r.mag.assign(a.mag.size() + b.mag.size(), 0);
  for (size_t i = 0; i < a.mag.size(); ++i) {
    uint64_t carry = 0;
    for (size_t j = 0; j < b.mag.size(); ++j) {
      uint64_t t = uint64_t(a.mag[i]) * b.mag[j] + r.mag[i + j] + carry;
      r.mag[i + j] = uint32_t(t);
      carry = t >> 32;
    }
    size_t k = i + b.mag.size();
    while (carry) {
      uint64_t t = uint64_t(r.mag[k]) + carry;
      r.mag[k++] = uint32_t(t);
      carry = t >> 32;
    }
  }
  r.trim();
  return r;
}

// mant * 2^shift as a Big (shift >= 0).
Big from_scaled(int64_t mant, int shift) {
  Big r;
  if (mant == 0) return r;
  r.sign = mant < 0 ? -1 : 1;
  uint64_t m = uint64_t(mant < 0 ? -mant : mant);
  int limbs = shift / 32, bits = shift % 32;
  r.mag.assign(size_t(limbs) + 3, 0);
  // m < 2^53, so m << bits (< 2^85) spans at most three limbs.
  unsigned __int128 v = static_cast<unsigned __int128>(m) << bits;
  r.mag[limbs] = uint32_t(v);
  r.mag[limbs + 1] = uint32_t(v >> 32);
  r.mag[limbs + 2] = uint32_t(v >> 64);
  r.trim();
  return r;
}

}  // namespace

double static_orient_bound(double ex, double ey, double ez) {
  const double b = kErrBoundA * 6.0 * ex * ey * ez * (1.0 + 1e-10);
  // Above 1e-270 a determinant that beats the bound has a permanent above the
  // dynamic filter's underflow threshold, so the stage-A analysis applies.
  if (!(b >= 1e-270) || !std::isfinite(b)) return 0.0;
  return b;
}

int orient_filtered(const double* a, const double* b, const double* c, const double* d) {
  const double adx = a[0] - d[0], ady = a[1] - d[1], adz = a[2] - d[2];
  const double bdx = b[0] - d[0], bdy = b[1] - d[1], bdz = b[2] - d[2];
  const double cdx = c[0] - d[0], cdy = c[1] - d[1], cdz = c[2] - d[2];
  const double det = orient_det(a, b, c, d);
  const double perm = (std::fabs(bdy * cdz) + std::fabs(bdz * cdy)) * std::fabs(adx) +
                      (std::fabs(cdy * adz) + std::fabs(cdz * ady)) * std::fabs(bdx) +
                      (std::fabs(ady * bdz) + std::fabs(adz * bdy)) * std::fabs(cdx);
  const double bound = kErrBoundA * perm;
  // Shewchuk's det is det[a-d, b-d, c-d] = -det[b-a, c-a, d-a].
  if (perm > kTiny) {
    if (det > bound) return -1;
    if (-det > bound) return 1;
  }
  return 0;
}

int orient_exact(const double* a, const double* b, const double* c, const double* d) {
  // Every finite double is mant * 2^exp with |mant| < 2^53; over the common
  // smallest exponent all twelve coordinates are integers, and so is the
  // determinant (the sign does not depend on that common power of two).
  const double* pts[4] = {a, b, c, d};
  int64_t mant[12];
  int expo[12];
  int lo = 1 << 30;
  for (int i = 0; i < 12; ++i) {
    double x = pts[i / 3][i % 3];
    if (x == 0.0) {
      mant[i] = 0;
      expo[i] = 0;
      continue;
    }
    int e;
    double f = std::frexp(x, &e);  // x = f * 2^e, 0.5 <= |f| < 1
    mant[i] = static_cast<int64_t>(std::ldexp(f, 53));
    expo[i] = e - 53;
    lo = std::min(lo, expo[i]);
  }
  Big v[12];
  for (int i = 0; i < 12; ++i) v[i] = mant[i] ? from_scaled(mant[i], expo[i] - lo) : Big{};
  const Big bx = sub(v[3], v[0]), by = sub(v[4], v[1]), bz = sub(v[5], v[2]);
  const Big cx = sub(v[6], v[0]), cy = sub(v[7], v[1]), cz = sub(v[8], v[2]);
  const Big dx = sub(v[9], v[0]), dy = sub(v[10], v[1]), dz = sub(v[11], v[2]);
  const Big m1 = sub(mul(cy, dz), mul(cz, dy));
  const Big m2 = sub(mul(cx, dz), mul(cz, dx));
  const Big m3 = sub(mul(cx, dy), mul(cy, dx));
  const Big det = add(sub(mul(bx, m1), mul(by, m2)), mul(bz, m3));
  return det.sign;
}

}  // namespace mintet

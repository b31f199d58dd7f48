// Flat hash maps from 64-bit codes to small values: one array of slots, so a
// copy is one memcpy-like vector copy and a lookup touches one cache line.
//
// Open addressing with linear probing and backward-shift deletion (no
// tombstones), Fibonacci hashing, load factor at most 3/4 (copies are the GA's
// main cost, so tables are kept small; probe runs stay short at this load).  The slot layout is
// a deterministic function of the sequence of inserts and erases, so anything
// that iterates a map in slot order stays reproducible; orders that reach a
// random choice are sorted anyway.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace mintet {

constexpr uint64_t kEmpty = ~uint64_t(0);

template <class V>
class FlatMap {
 public:
  // The key in two 32-bit halves keeps the slot 4-byte aligned: a 12-byte value
  // makes a 20-byte slot, not 24, and copies shrink by a sixth.
  struct Slot {
    uint32_t key_lo, key_hi;
    V val;
    uint64_t key() const { return uint64_t(key_hi) << 32 | key_lo; }
    void set_key(uint64_t k) {
      key_lo = uint32_t(k);
      key_hi = uint32_t(k >> 32);
    }
  };

  explicit FlatMap(size_t expected = 8) { reset(expected); }

  void reset(size_t expected) {
    size_t cap = 16;
    while (3 * cap < 4 * expected) cap <<= 1;
    slots_.assign(cap, empty_slot());
    mask_ = cap - 1;
    shift_ = 64 - log2(cap);
    size_ = 0;
  }

  size_t size() const { return size_; }
  size_t capacity() const { return slots_.size(); }
  const std::vector<Slot>& slots() const { return slots_; }

  V* find(uint64_t key) {
    for (size_t i = home(key);; i = (i + 1) & mask_) {
      Slot& s = slots_[i];
      const uint64_t k = s.key();
      if (k == key) return &s.val;
      if (k == kEmpty) return nullptr;
    }
  }
  const V* find(uint64_t key) const { return const_cast<FlatMap*>(this)->find(key); }
  bool contains(uint64_t key) const { return find(key) != nullptr; }

  // Inserts `key` (which must be absent); the returned reference is valid until the next insert or erase.
  V& insert(uint64_t key, const V& val) {
    if (4 * (size_ + 1) > 3 * slots_.size()) grow();
    size_t i = home(key);
    while (slots_[i].key() != kEmpty) i = (i + 1) & mask_;
    slots_[i].set_key(key);
    slots_[i].val = val;
    ++size_;
    return slots_[i].val;
  }

  bool erase(uint64_t key) {
    size_t i = home(key);
    for (;; i = (i + 1) & mask_) {
      if (slots_[i].key() == key) break;
      if (slots_[i].key() == kEmpty) return false;
    }
    // Backward shift: move later members of the probe run into the hole when
    // their home position does not lie cyclically in (hole, their slot].
    size_t j = i;
    for (;;) {
      j = (j + 1) & mask_;
      if (slots_[j].key() == kEmpty) break;
      size_t h = home(slots_[j].key());
      bool stays = (i <= j) ? (i < h && h <= j) : (i < h || h <= j);
      if (!stays) {
        slots_[i] = slots_[j];
        i = j;
      }
    }
    slots_[i].set_key(kEmpty);
    --size_;
    return true;
  }

 private:
  static Slot empty_slot() {
    Slot s{};
    s.set_key(kEmpty);
    return s;
  }
  static int log2(size_t x) {
    int k = 0;
    while ((size_t(1) << k) < x) ++k;
    return k;
  }
  size_t home(uint64_t key) const { return size_t((key * 0x9E3779B97F4A7C15ull) >> shift_); }

  void grow() {
    std::vector<Slot> old;
    old.swap(slots_);
    size_t cap = old.size() * 2;
    slots_.assign(cap, empty_slot());
    mask_ = cap - 1;
    shift_ = 64 - log2(cap);
    size_ = 0;
    for (const Slot& s : old)
      if (s.key() != kEmpty) insert(s.key(), s.val);
  }

  std::vector<Slot> slots_;
  size_t mask_ = 0;
  int shift_ = 60;
  size_t size_ = 0;
};

struct Empty {};
using FlatSet = FlatMap<Empty>;

}  // namespace mintet

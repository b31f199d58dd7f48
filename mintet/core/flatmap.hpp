// Flat hash maps from 64-bit codes to small values, copy-on-write by chunks.
//
// Open addressing with linear probing and backward-shift deletion (no
// tombstones), Fibonacci hashing, load factor at most 3/4.  The slots live in
// chunks of 32 (one chunk up to 512 slots); a copy of a map shares every chunk (one pointer and one
// count per chunk) and a write clones only the chunk it touches.  A GA child
// is its parent plus one flip, which touches a few dozen slots: at n = 1000 a
// copy shares ~400 chunks instead of copying ~500 KB.  Freed chunks go to a
// per-thread free list, so a clone costs a pop and a memcpy, not a malloc.
// Counts are not atomic: a map and its copies stay in one thread.
//
// find() reads; find_mut() and every insert / erase make the touched chunks
// this map's own.  A pointer from find() must not be used after a write to the
// same map (the write may clone the chunk it points into); one from
// find_mut() stays valid until the next insert or erase.
//
// The slot layout is a deterministic function of the sequence of inserts and
// erases, so iteration order is reproducible; orders that reach a random
// choice are sorted anyway.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace mintet {

constexpr uint64_t kEmpty = ~uint64_t(0);

// Retired chunks of one type, reused before new ones are allocated (per thread,
// at most 16,384 kept: about 20 MB of table chunks).
template <class Chunk>
struct ChunkPool {
  static std::vector<Chunk*>& spare() {
    static thread_local std::vector<Chunk*> pool;
    return pool;
  }
  static Chunk* take() {
    std::vector<Chunk*>& pool = spare();
    if (pool.empty()) return new Chunk;
    Chunk* c = pool.back();
    pool.pop_back();
    return c;
  }
  static void give(Chunk* c) { give(spare(), c); }
  static void give(std::vector<Chunk*>& pool, Chunk* c) {
    if (pool.size() < 16384)
      pool.push_back(c);
    else
      delete c;
  }
  // A private copy of a shared chunk (its count drops by one).
  static Chunk* unshare(Chunk* c) {
    Chunk* own = take();
    std::memcpy(static_cast<void*>(own), static_cast<const void*>(c), sizeof(Chunk));
    own->refs = 1;
    --c->refs;
    return own;
  }
};

template <class V>
class FlatMap {
 public:
  // The key in two 32-bit halves keeps the slot 4-byte aligned: a 12-byte value
  // makes a 20-byte slot, not 24.
  struct Slot {
    uint32_t key_lo, key_hi;
    V val;
    uint64_t key() const { return uint64_t(key_hi) << 32 | key_lo; }
    void set_key(uint64_t k) {
      key_lo = uint32_t(k);
      key_hi = uint32_t(k >> 32);
    }
  };
  // Chunks of 32 slots; a table of at most kWhole slots is one chunk, so that a
  // small chromosome (whose flips touch most of it anyway) copies in one piece.
  static constexpr int kShift = 5, kWhole = 9;

  explicit FlatMap(size_t expected = 8) { reset(expected); }
  FlatMap(const FlatMap& o)
      : chunks_(o.chunks_), mask_(o.mask_), shift_(o.shift_), cshift_(o.cshift_), size_(o.size_) {
    share();
  }
  FlatMap& operator=(const FlatMap& o) {
    if (this != &o) {
      for (Chunk* c : o.chunks_) ++c->refs;  // before releasing: o may share our chunks
      release();
      chunks_ = o.chunks_;
      mask_ = o.mask_;
      shift_ = o.shift_;
      cshift_ = o.cshift_;
      size_ = o.size_;
    }
    return *this;
  }
  ~FlatMap() { release(); }

  void reset(size_t expected) {
    release();
    size_t cap = size_t(1) << kShift;
    while (3 * cap < 4 * expected) cap <<= 1;
    allocate(cap);
  }

  size_t size() const { return size_; }
  size_t capacity() const { return mask_ + 1; }
  // Bytes this map's chunks hold (shared chunks counted in full) and its pointer array.
  size_t bytes() const {
    return chunks_.size() * (sizeof(Chunk) + (size_t(1) << cshift_) * sizeof(Slot) + sizeof(Chunk*));
  }

  // Visits every (key, value) in slot order.
  template <class F>
  void each(F f) const {
    for (const Chunk* c : chunks_) each_in(c, f);
  }

  // The same for the slots this map does not share with `other`: a chunk both
  // hold is one piece of memory, so its keys are other's keys too (a chromosome
  // shares with its copy every chunk the copy's flips have not written).
  template <class F>
  void each_unshared(const FlatMap& other, F f) const {
    const bool aligned = other.mask_ == mask_ && other.cshift_ == cshift_;
    for (size_t ci = 0; ci < chunks_.size(); ++ci)
      if (!aligned || other.chunks_[ci] != chunks_[ci]) each_in(chunks_[ci], f);
  }

  const V* find(uint64_t key) const {
    for (size_t i = home(key);; i = (i + 1) & mask_) {
      const Slot& s = at(i);
      const uint64_t k = s.key();
      if (k == key) return &s.val;
      if (k == kEmpty) return nullptr;
    }
  }
  V* find_mut(uint64_t key) {
    for (size_t i = home(key);; i = (i + 1) & mask_) {
      const Slot& s = at(i);
      const uint64_t k = s.key();
      if (k == key) return &mut(i).val;
      if (k == kEmpty) return nullptr;
    }
  }
  bool contains(uint64_t key) const { return find(key) != nullptr; }
  // Starts loading the slot where a lookup of `key` begins (large tables miss the caches).
  void prefetch(uint64_t key) const {
    const size_t i = home(key);
    __builtin_prefetch(&at(i));
  }

  // Inserts `key` (which must be absent); the returned reference is valid until the next insert or erase.
  V& insert(uint64_t key, const V& val) {
    if (4 * (size_ + 1) > 3 * capacity()) grow();
    size_t i = home(key);
    while (at(i).key() != kEmpty) i = (i + 1) & mask_;
    Slot& s = mut(i);
    s.set_key(key);
    s.val = val;
    ++size_;
    return s.val;
  }

  bool erase(uint64_t key) {
    const size_t i = slot_of(key);
    if (i == capacity()) return false;
    erase_slot(i);
    return true;
  }

  // The slot of `key` (capacity() when absent), its value, and erasing it: a record
  // looked at before it goes is searched for once.  Slot numbers stay valid until the
  // next insert or erase.
  size_t slot_of(uint64_t key) const {
    for (size_t i = home(key);; i = (i + 1) & mask_) {
      const uint64_t k = at(i).key();
      if (k == key) return i;
      if (k == kEmpty) return capacity();
    }
  }
  V& value_mut(size_t i) { return mut(i).val; }
  void erase_slot(size_t i) {
    // Backward shift: move later members of the probe run into the hole when
    // their home position does not lie cyclically in (hole, their slot].
    size_t j = i;
    for (;;) {
      j = (j + 1) & mask_;
      if (at(j).key() == kEmpty) break;
      size_t h = home(at(j).key());
      bool stays = (i <= j) ? (i < h && h <= j) : (i < h || h <= j);
      if (!stays) {
        mut(i) = at(j);
        i = j;
      }
    }
    mut(i).set_key(kEmpty);
    --size_;
  }

 private:
  struct Chunk {
    uint32_t refs;
    Slot slots[];  // 2^cshift_ of them
  };
  // Retired chunks by size (per thread; at most ~20 MB of the 32-slot ones).
  static std::vector<Chunk*>& spare(int cshift) {
    static thread_local std::vector<Chunk*> pools[kWhole + 1];
    return pools[cshift];
  }
  // The pool is passed in where one call takes or gives many chunks: each lookup of
  // a thread_local in a shared library is a call (__tls_get_addr), not a load.
  static Chunk* take(int cshift) { return take(spare(cshift), cshift); }
  static Chunk* take(std::vector<Chunk*>& pool, int cshift) {
    if (!pool.empty()) {
      Chunk* c = pool.back();
      pool.pop_back();
      return c;
    }
    return static_cast<Chunk*>(::operator new(sizeof(Chunk) + (size_t(1) << cshift) * sizeof(Slot)));
  }
  static void give(std::vector<Chunk*>& pool, Chunk* c, int cshift) {
    if (pool.size() < (size_t(16384) >> (cshift - kShift)))
      pool.push_back(c);
    else
      ::operator delete(c);
  }

  template <class F>
  void each_in(const Chunk* c, F& f) const {
    const size_t per = size_t(1) << cshift_;
    for (size_t i = 0; i < per; ++i)
      if (c->slots[i].key() != kEmpty) f(c->slots[i].key(), c->slots[i].val);
  }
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
  const Slot& at(size_t i) const { return chunks_[i >> cshift_]->slots[i & ((size_t(1) << cshift_) - 1)]; }
  Slot& mut(size_t i) {
    Chunk*& c = chunks_[i >> cshift_];
    if (c->refs > 1) {  // shared: this map gets its own copy of the chunk
      Chunk* own = take(cshift_);
      std::memcpy(static_cast<void*>(own), static_cast<const void*>(c),
                  sizeof(Chunk) + (size_t(1) << cshift_) * sizeof(Slot));
      own->refs = 1;
      --c->refs;
      c = own;
    }
    return c->slots[i & ((size_t(1) << cshift_) - 1)];
  }
  void share() {
    for (Chunk* c : chunks_) ++c->refs;
  }
  void release() {
    std::vector<Chunk*>* pool = nullptr;
    for (Chunk* c : chunks_)
      if (--c->refs == 0) {
        if (!pool) pool = &spare(cshift_);
        give(*pool, c, cshift_);
      }
    chunks_.clear();
  }
  void allocate(size_t cap) {
    const int lg = log2(cap);
    cshift_ = lg <= kWhole ? lg : kShift;
    chunks_.resize(cap >> cshift_);
    const Slot e = empty_slot();
    const size_t per = size_t(1) << cshift_;
    std::vector<Chunk*>& pool = spare(cshift_);
    for (Chunk*& c : chunks_) {
      c = take(pool, cshift_);
      c->refs = 1;
      for (size_t i = 0; i < per; ++i) c->slots[i] = e;
    }
    mask_ = cap - 1;
    shift_ = 64 - lg;
    size_ = 0;
  }
  void grow() {
    std::vector<Chunk*> old;
    old.swap(chunks_);
    const int old_cshift = cshift_;
    allocate(2 * ((mask_ + 1)));
    const size_t per = size_t(1) << old_cshift;
    for (Chunk* c : old)
      for (size_t i = 0; i < per; ++i)
        if (c->slots[i].key() != kEmpty) insert(c->slots[i].key(), c->slots[i].val);
    std::vector<Chunk*>& pool = spare(old_cshift);
    for (Chunk* c : old)
      if (--c->refs == 0) give(pool, c, old_cshift);
  }

  std::vector<Chunk*> chunks_;
  size_t mask_ = 0;
  int shift_ = 60;
  int cshift_ = kShift;  // log2 of the slots per chunk
  size_t size_ = 0;
};

struct Empty {};
using FlatSet = FlatMap<Empty>;

// A vector, copy-on-write by chunks of 32 items like FlatMap's: the candidate
// sets (a swap-remove writes two items) are the other big part of a chromosome.
template <class T>
class CowVec {
 public:
  static constexpr size_t kShift = 5, kChunk = size_t(1) << kShift;

  CowVec() = default;
  CowVec(const CowVec& o) : chunks_(o.chunks_), size_(o.size_) {
    for (Chunk* c : chunks_) ++c->refs;
  }
  CowVec& operator=(const CowVec& o) {
    if (this != &o) {
      for (Chunk* c : o.chunks_) ++c->refs;
      release();
      chunks_ = o.chunks_;
      size_ = o.size_;
    }
    return *this;
  }
  ~CowVec() { release(); }

  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  size_t bytes() const { return chunks_.size() * (sizeof(Chunk) + sizeof(Chunk*)); }
  const T& operator[](size_t i) const { return chunks_[i >> kShift]->items[i & (kChunk - 1)]; }
  const T& back() const { return (*this)[size_ - 1]; }
  void set(size_t i, const T& v) { mut(i) = v; }
  void push_back(const T& v) {
    if (size_ == chunks_.size() * kChunk) {
      Chunk* c = Pool::take();
      c->refs = 1;
      chunks_.push_back(c);
    }
    mut(size_) = v;
    ++size_;
  }
  void pop_back() {
    --size_;
    // A chunk left empty goes, so copies do not share dead storage.
    if ((size_ & (kChunk - 1)) == 0 && chunks_.size() > (size_ >> kShift)) {
      Chunk* c = chunks_.back();
      chunks_.pop_back();
      if (--c->refs == 0) Pool::give(c);
    }
  }
  void clear() {
    release();
    size_ = 0;
  }

 private:
  struct Chunk {
    uint32_t refs;
    T items[kChunk];
  };
  using Pool = ChunkPool<Chunk>;
  T& mut(size_t i) {
    Chunk*& c = chunks_[i >> kShift];
    if (c->refs > 1) c = Pool::unshare(c);
    return c->items[i & (kChunk - 1)];
  }
  void release() {
    std::vector<Chunk*>* pool = nullptr;
    for (Chunk* c : chunks_)
      if (--c->refs == 0) {
        if (!pool) pool = &Pool::spare();
        Pool::give(*pool, c);
      }
    chunks_.clear();
  }

  std::vector<Chunk*> chunks_;
  size_t size_ = 0;
};

}  // namespace mintet

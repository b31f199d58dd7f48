#include "population.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace mintet {

Population::Population(std::vector<TetraPtr> members_in, Rng rng_) : rng(rng_), members_(std::move(members_in)) {
  if (members_.empty()) throw std::invalid_argument("a population needs at least one member");
  for (const auto& m : members_)
    if (!m || m->P != members_.front()->P) throw std::invalid_argument("members of different problems");
  fit.reserve(members_.size());
  for (const auto& m : members_) {
    fit.push_back(m->internal_edges());
    zkey_.push_back(m->zkey);
  }
  deferred_.resize(members_.size());
  best_ever = members_[best_index()];
}

TetraPtr Population::clone(const Tetra& t) const {
  if (spare_.empty()) return std::make_shared<Tetra>(t);
  TetraPtr p = std::move(spare_.back());
  spare_.pop_back();
  *p = t;  // vectors keep their capacity: a copy without allocation
  return p;
}

const TetraPtr& Population::member(size_t i) const {
  Deferred& d = deferred_[i];
  if (!d.base) return members_[i];
  // Nobody else holds the parent (its population moved on, no sibling is left):
  // the child is made in its storage.
  TetraPtr t = d.base.use_count() == 1 ? std::move(d.base) : clone(*d.base);
  d.base.reset();
  make_flip(*t, d.flip);
  // The fitness and fingerprint were taken from the flip when the child was deferred;
  // a disagreement would steer the search by values no chromosome has.
  if (t->internal_edges() != fit[i] || t->zkey != zkey_[i])
    throw std::logic_error("a deferred child differs from what its flip promised");
  members_[i] = std::move(t);
  return members_[i];
}

const std::vector<TetraPtr>& Population::members() const {
  for (size_t i = 0; i < members_.size(); ++i) member(i);
  return members_;
}

bool Population::holds(uint64_t key) const { return std::find(zkey_.begin(), zkey_.end(), key) != zkey_.end(); }

void Population::set_member(size_t i, TetraPtr t) {
  if (i >= members_.size()) throw std::out_of_range("no such member");
  if (!t || t->P != best_ever->P) throw std::invalid_argument("a member of another problem");
  fit[i] = t->internal_edges();
  zkey_[i] = t->zkey;
  deferred_[i].base.reset();
  members_[i] = std::move(t);
}

void Population::Next::add(TetraPtr t) {
  fit.push_back(t->internal_edges());
  zkey.push_back(t->zkey);
  members.push_back(std::move(t));
  deferred.emplace_back();
}

void Population::Next::defer(TetraPtr parent, const Flip& f) {
  fit.push_back(parent->internal_edges() + edge_change(f));
  zkey.push_back(zkey_after(*parent, f));
  members.emplace_back();
  deferred.push_back(Deferred{std::move(parent), f});
}

void Population::Next::reserve(size_t k) {
  members.reserve(k);
  deferred.reserve(k);
  fit.reserve(k);
  zkey.reserve(k);
}

void Population::retire(TetraPtr& t) const {
  if (t && t.use_count() == 1) spare_.push_back(std::move(t));
}

void Population::replace_all(Next next) {
  if (next.size() != members_.size()) throw std::invalid_argument("a generation must keep the population's size");
  for (size_t i = 0; i < members_.size(); ++i) {
    retire(members_[i]);
    retire(deferred_[i].base);
  }
  members_ = std::move(next.members);
  deferred_ = std::move(next.deferred);
  fit = std::move(next.fit);
  zkey_ = std::move(next.zkey);
}

std::vector<size_t> Population::ranking(size_t k) const {
  // (fitness, index) pairs sort to the stable order by fitness directly, without a
  // comparator that looks each index up; a generation needs only its few elites.
  k = std::min(k, fit.size());
  std::vector<std::pair<int64_t, size_t>> keyed(fit.size());
  for (size_t i = 0; i < fit.size(); ++i) keyed[i] = {fit[i], i};
  std::partial_sort(keyed.begin(), keyed.begin() + std::ptrdiff_t(k), keyed.end());
  std::vector<size_t> order(k);
  for (size_t i = 0; i < k; ++i) order[i] = keyed[i].second;
  return order;
}

size_t Population::best_index() const { return size_t(std::min_element(fit.begin(), fit.end()) - fit.begin()); }

GenStats Population::stats(int64_t f23, int64_t f32, int64_t cx, int64_t att) const {
  return GenStats{generation, *std::min_element(fit.begin(), fit.end()), *std::max_element(fit.begin(), fit.end()),
                  mean_fitness(), distinct(), f23, f32, cx, att};
}

double Population::mean_fitness() const {
  int64_t sum = 0;
  for (int64_t f : fit) sum += f;
  return double(sum) / double(fit.size());
}

int64_t Population::distinct() const {
  // Fingerprints are mixed 64-bit hashes, so their low bits can index an
  // open-addressing set of at least twice the population's size: no sort of a copy.
  size_t cap = 16;
  while (cap < 2 * zkey_.size()) cap *= 2;
  std::vector<uint64_t> slot(cap);
  std::vector<char> used(cap, 0);
  int64_t count = 0;
  for (uint64_t key : zkey_) {
    size_t i = size_t(key) & (cap - 1);
    while (used[i] && slot[i] != key) i = (i + 1) & (cap - 1);
    if (!used[i]) {
      used[i] = 1;
      slot[i] = key;
      ++count;
    }
  }
  return count;
}

void Population::note_best() {
  const size_t b = best_index();
  if (fit[b] < best_ever->internal_edges()) {
    best_ever = member(b);
    best_generation = generation;
  }
}

}  // namespace mintet

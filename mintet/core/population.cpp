#include "population.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace mintet {

Population::Population(std::vector<TetraPtr> members_, Rng rng_) : members(std::move(members_)), rng(rng_) {
  if (members.empty()) throw std::invalid_argument("a population needs at least one member");
  for (const auto& m : members)
    if (!m || m->P != members.front()->P) throw std::invalid_argument("members of different problems");
  fit.reserve(members.size());
  for (const auto& m : members) fit.push_back(m->internal_edges());
  best_ever = members[best_index()];
}

TetraPtr Population::clone(const Tetra& t) {
  if (spare_.empty()) return std::make_shared<Tetra>(t);
  TetraPtr p = std::move(spare_.back());
  spare_.pop_back();
  *p = t;  // vectors keep their capacity: a copy without allocation
  return p;
}

void Population::set_member(size_t i, TetraPtr t) {
  if (i >= members.size()) throw std::out_of_range("no such member");
  if (!t || t->P != members.front()->P) throw std::invalid_argument("a member of another problem");
  fit[i] = t->internal_edges();
  members[i] = std::move(t);
}

void Population::replace_all(std::vector<TetraPtr> next) {
  for (TetraPtr& old : members)
    if (old.use_count() == 1) spare_.push_back(std::move(old));
  members = std::move(next);
  for (size_t i = 0; i < members.size(); ++i) fit[i] = members[i]->internal_edges();
}

std::vector<size_t> Population::ranking() const {
  std::vector<size_t> order(fit.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return fit[a] < fit[b]; });
  return order;
}

size_t Population::best_index() const { return size_t(std::min_element(fit.begin(), fit.end()) - fit.begin()); }

GenStats Population::stats(int64_t f23, int64_t f32, int64_t cx, int64_t att) const {
  std::vector<uint64_t> keys;
  keys.reserve(members.size());
  for (const auto& m : members) keys.push_back(m->zkey);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  int64_t sum = 0;
  for (int64_t f : fit) sum += f;
  return GenStats{generation,
                  *std::min_element(fit.begin(), fit.end()),
                  *std::max_element(fit.begin(), fit.end()),
                  double(sum) / double(fit.size()),
                  int64_t(keys.size()),
                  f23,
                  f32,
                  cx,
                  att};
}

void Population::note_best() {
  const size_t b = best_index();
  if (fit[b] < best_ever->internal_edges()) {
    best_ever = members[b];
    best_generation = generation;
  }
}

}  // namespace mintet

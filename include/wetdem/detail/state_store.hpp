#pragma once
/// \file detail/state_store.hpp
/// Per-contact history storage that vanishes for empty states: a list of contacts of a stateless
/// model allocates no history at all.

#include <type_traits>
#include <vector>

namespace wetdem::detail {

template <class S, bool Empty = std::is_empty_v<S>> class StateStore {
public:
  S& operator[](std::size_t k) { return v_[k]; }
  const S& operator[](std::size_t k) const { return v_[k]; }
  void clear() { v_.clear(); }
  void reserve(std::size_t n) { v_.reserve(n); }
  void resize(std::size_t n) { v_.resize(n); }
  void push_back(const S& s) { v_.push_back(s); }
  void swap(StateStore& o) { v_.swap(o.v_); }
  std::size_t bytes() const { return v_.size() * sizeof(S); }

private:
  std::vector<S> v_;
};

template <class S> class StateStore<S, true> {
public:
  S& operator[](std::size_t) { return s_; }
  const S& operator[](std::size_t) const { return s_; }
  void clear() {}
  void reserve(std::size_t) {}
  void resize(std::size_t) {}
  void push_back(const S&) {}
  void swap(StateStore&) {}
  std::size_t bytes() const { return 0; }

private:
  S s_;
};

} // namespace wetdem::detail

#pragma once
/// \file contact_events.hpp
/// A list of the bridge events of one step, in the order the contacts were evaluated (which is the
/// deterministic order of the contact list, independent of how particles are stored).

#include <vector>

#include "contact.hpp"

namespace wetdem {

template <class T> class ContactEvents {
public:
  void formed(Index contact, T volume) { events_.push_back({contact, EventKind::formed, volume}); }
  void ruptured(Index contact, T volume) {
    events_.push_back({contact, EventKind::ruptured, volume});
  }
  void clear() { events_.clear(); }
  /// Appends another list's events (the per-thread lists of a threaded kernel, in thread order).
  void append(const ContactEvents& o) { events_.insert(events_.end(), o.begin(), o.end()); }
  /// Appends the events of several lists, each in slot order and no slot in two of them, in
  /// slot order (the per-range lists of Walls::evaluate_parts, so that the events come as one
  /// evaluate() would record them).
  void merge(const std::vector<ContactEvents>& parts) {
    std::vector<std::size_t> at(parts.size(), 0);
    for (;;) {
      std::size_t next = parts.size();
      for (std::size_t q = 0; q < parts.size(); ++q)
        if (at[q] < parts[q].size() &&
            (next == parts.size() ||
             parts[q].events_[at[q]].contact < parts[next].events_[at[next]].contact))
          next = q;
      if (next == parts.size())
        return;
      events_.push_back(parts[next].events_[at[next]++]);
    }
  }
  /// The events recorded after the first `n`.
  ContactEvents since(std::size_t n) const {
    ContactEvents out;
    out.events_.assign(events_.begin() + std::ptrdiff_t(n), events_.end());
    return out;
  }
  const std::vector<ContactEvent<T>>& events() const { return events_; }
  std::size_t size() const { return events_.size(); }
  auto begin() const { return events_.begin(); }
  auto end() const { return events_.end(); }

private:
  std::vector<ContactEvent<T>> events_;
};

} // namespace wetdem

// A small per-thread memo of a function of a model's coefficients (the valid region of
// kb4 and opencv8, which takes thousands of evaluations of the mapping's derivative to
// find), keyed on the coefficients' values: correct for any parameters, and with several
// entries so that alternating between the cameras of a rig (issue 11), a few coefficient
// sets per cost evaluation, finds each of them (a single entry made that ~100x slower).
#pragma once

#include <algorithm>
#include <array>

namespace camcalib::detail {

template <int NumKeys, int NumEntries = 8>
class CoefficientCache {
 public:
  /// compute() for `key`, from the memo when these exact values were seen recently.
  template <typename Compute>
  double get(const double* key, const Compute& compute) {
    for (Entry& e : entries_) {
      if (e.valid && std::equal(key, key + NumKeys, e.key.begin())) return e.value;
    }
    Entry& e = entries_[static_cast<size_t>(next_)];
    next_ = (next_ + 1) % NumEntries;
    e.value = compute();
    std::copy(key, key + NumKeys, e.key.begin());
    e.valid = true;
    return e.value;
  }

 private:
  struct Entry {
    bool valid = false;
    std::array<double, NumKeys> key{};
    double value = 0.0;
  };
  std::array<Entry, NumEntries> entries_{};
  int next_ = 0;
};

}  // namespace camcalib::detail

#pragma once
// The paper's exploration end-condition (section V-A): after each regular optimization (every
// T_e new edges) the number of new active vertices S_nv is compared with T_e / (k + 1). When the
// space is densely explored, every new vertex gets its tracking edge and all k loop edges, so few
// vertices carry many edges; once that holds c times in a row, exploration is complete.

#include <cstddef>

namespace subslam {

class EndCondition {
 public:
  EndCondition(std::size_t new_edges_threshold, std::size_t loop_candidates, int required_count)
      : threshold_(static_cast<double>(new_edges_threshold) /
                   static_cast<double>(loop_candidates + 1)),
        required_(required_count) {}

  /// Records one regular optimization's S_nv; returns whether exploration is now complete.
  bool record(std::size_t new_active_vertices) {
    if (static_cast<double>(new_active_vertices) <= threshold_) {
      ++counter_;
    } else {
      counter_ = 0;  // the situation must continue for some time: consecutive rounds only
    }
    if (counter_ >= required_) complete_ = true;
    return complete_;
  }

  bool complete() const { return complete_; }
  int counter() const { return counter_; }
  double threshold() const { return threshold_; }

 private:
  double threshold_;
  int required_;
  int counter_ = 0;
  bool complete_ = false;
};

}  // namespace subslam

#pragma once
// One correspondence between two Features: `query` indexes the first (a), `train` the second
// (b), `distance` is the descriptor distance (Hamming bits for binary descriptors).

namespace subslam {

struct Match {
  int query = -1;
  int train = -1;
  int distance = 0;

  friend bool operator==(const Match&, const Match&) = default;
};

}  // namespace subslam

#pragma once
// PlaceRecognizer: the policy that finds earlier keyframes looking like the current frame
// (paper, section III "Place Recognition") and measures appearance distance (keyframe
// condition (2)). Contract, for a type P, a `Features f`, ids and a count k:
//
//   p.add(id, f);                        // store a keyframe (ids unique; any order)
//   p.query(f, k, newest_allowed)        // -> std::vector<PlaceCandidate>: at most k stored
//                                        //    keyframes with id <= newest_allowed, best first
//                                        //    (higher score = more similar; ties by lower id)
//   p.distance(f, id)                    // -> double in [0, 1]: 0 = same appearance,
//                                        //    1 = nothing in common; throws for an unknown id
//   p.remove(id);                        // forget a keyframe (unknown ids are ignored)
//   p.size()                             // -> number of stored keyframes
//
// The index gap of the paper ("far enough from the current frame") is the caller's choice of
// newest_allowed, e.g. current id - gap. Default implementation: BowPlaceRecognizer.

#include <concepts>
#include <cstddef>
#include <vector>

#include "subslam/core/ids.hpp"
#include "subslam/features/features.hpp"

namespace subslam {

struct PlaceCandidate {
  KeyframeId id = invalid_id<KeyframeId>;
  double score = 0.0;
  friend bool operator==(const PlaceCandidate&, const PlaceCandidate&) = default;
};

template <typename P>
concept PlaceRecognizer = requires(P p, const P cp, const Features& f, KeyframeId id,
                                   std::size_t k) {
  p.add(id, f);
  { p.query(f, k, id) } -> std::same_as<std::vector<PlaceCandidate>>;
  { p.distance(f, id) } -> std::convertible_to<double>;
  p.remove(id);
  { cp.size() } -> std::convertible_to<std::size_t>;
};

}  // namespace subslam

#pragma once
// Inverted-index database of bag-of-words vectors: for every word, the keyframes containing it
// with their weights. A query visits only the posting lists of its own words and accumulates
// the L1 score as a sum of min(q_i, d_i) (see l1_score), so its cost grows with the number of
// shared entries, not with the number of keyframes.
//
// Thread safety: none; queries reuse internal buffers (one database per thread, or a lock).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/core/ids.hpp"
#include "subslam/place/bow_vector.hpp"
#include "subslam/place/place_recognizer.hpp"

namespace subslam {

class BowDatabase {
 public:
  struct Options {
    /// Divide scores by the best score among stored keyframes newer than `newest_allowed` (the
    /// recent neighbours the index gap excludes), as DBoW2 normalizes by the previous frame's
    /// score; left raw when there is no such neighbour. Makes thresholds independent of how
    /// distinctive a scene is.
    bool normalize_by_best_neighbour = false;
    /// Candidates scoring below this (after normalization) are not returned.
    double min_score = 0.0;

    void validate() const {
      if (!std::isfinite(min_score) || min_score < 0.0)
        throw Error(ErrorKind::invalid_argument,
                    "BowDatabase::Options::min_score must be finite and non-negative");
    }
  };

  BowDatabase() = default;
  explicit BowDatabase(const Options& options) : options_(options) { options_.validate(); }

  /// Stores `bow` under `id`; throws invalid_argument for a duplicate or invalid id or a vector
  /// that is not sorted by word with positive weights.
  void add(KeyframeId id, BowVector bow) {
    if (id == invalid_id<KeyframeId>)
      throw Error(ErrorKind::invalid_argument, "BowDatabase::add: invalid keyframe id");
    if (slot_of_.count(id) != 0)
      throw Error(ErrorKind::invalid_argument,
                  "BowDatabase::add: keyframe " + std::to_string(id) + " is already stored");
    for (std::size_t i = 0; i < bow.entries.size(); ++i) {
      const BowEntry& e = bow.entries[i];
      if (!(e.weight > 0.0F) || !std::isfinite(e.weight) ||
          (i > 0 && bow.entries[i - 1].word >= e.word))
        throw Error(ErrorKind::invalid_argument,
                    "BowDatabase::add: the vector must be sorted by word with positive weights");
    }
    std::uint32_t slot = 0;
    if (!free_slots_.empty()) {
      slot = free_slots_.back();
      free_slots_.pop_back();
      slot_id_[slot] = id;
      slot_bow_[slot] = std::move(bow);
    } else {
      slot = static_cast<std::uint32_t>(slot_id_.size());
      slot_id_.push_back(id);
      slot_bow_.push_back(std::move(bow));
      accumulator_.push_back(0.0);
    }
    slot_of_.emplace(id, slot);
    const auto& entries = slot_bow_[slot].entries;
    if (!entries.empty() && entries.back().word >= postings_.size())
      postings_.resize(entries.back().word + std::size_t{1});
    for (const BowEntry& e : entries) postings_[e.word].push_back({slot, e.weight});
  }

  /// Forgets `id`; returns false when it was not stored.
  bool remove(KeyframeId id) {
    const auto it = slot_of_.find(id);
    if (it == slot_of_.end()) return false;
    const std::uint32_t slot = it->second;
    for (const BowEntry& e : slot_bow_[slot].entries) {
      auto& list = postings_[e.word];
      const auto p = std::find_if(list.begin(), list.end(),
                                  [slot](const Posting& q) { return q.slot == slot; });
      *p = list.back();
      list.pop_back();
    }
    slot_bow_[slot].entries.clear();
    slot_id_[slot] = invalid_id<KeyframeId>;
    free_slots_.push_back(slot);
    slot_of_.erase(it);
    return true;
  }

  /// At most k stored keyframes with id <= newest_allowed sharing a word with `bow`, best first
  /// (ties: lower id first). `out` is overwritten.
  void query(const BowVector& bow, std::size_t k, KeyframeId newest_allowed,
             std::vector<PlaceCandidate>& out) {
    out.clear();
    touched_.clear();
    for (const BowEntry& e : bow.entries) {
      if (e.word >= postings_.size()) break;  // entries are sorted: later words are larger
      const double q = e.weight;
      for (const Posting& p : postings_[e.word]) {
        double& a = accumulator_[p.slot];
        if (a == 0.0) touched_.push_back(p.slot);
        a += std::min(q, static_cast<double>(p.weight));
      }
    }
    double best_neighbour = 0.0;
    for (const std::uint32_t slot : touched_) {
      const double s = accumulator_[slot];
      accumulator_[slot] = 0.0;
      if (slot_id_[slot] <= newest_allowed) {
        out.push_back({slot_id_[slot], s});
      } else {
        best_neighbour = std::max(best_neighbour, s);
      }
    }
    const auto better = [](const PlaceCandidate& a, const PlaceCandidate& b) {
      return a.score > b.score || (a.score == b.score && a.id < b.id);
    };
    const std::size_t n = std::min(k, out.size());
    std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n), out.end(), better);
    out.resize(n);
    if (options_.normalize_by_best_neighbour && best_neighbour > 0.0)
      for (auto& c : out) c.score /= best_neighbour;
    while (!out.empty() && out.back().score < options_.min_score) out.pop_back();
  }

  std::vector<PlaceCandidate> query(const BowVector& bow, std::size_t k,
                                    KeyframeId newest_allowed) {
    std::vector<PlaceCandidate> out;
    query(bow, k, newest_allowed, out);
    return out;
  }

  /// L1 score of `bow` against stored keyframe `id` (throws for an unknown id).
  double score(const BowVector& bow, KeyframeId id) const { return l1_score(bow, bow_vector(id)); }

  bool contains(KeyframeId id) const { return slot_of_.count(id) != 0; }
  const BowVector& bow_vector(KeyframeId id) const {
    const auto it = slot_of_.find(id);
    if (it == slot_of_.end())
      throw Error(ErrorKind::invalid_argument,
                  "BowDatabase: keyframe " + std::to_string(id) + " is not stored");
    return slot_bow_[it->second];
  }
  std::size_t size() const { return slot_of_.size(); }
  bool empty() const { return slot_of_.empty(); }
  const Options& options() const { return options_; }

  void clear() {
    postings_.clear();
    slot_id_.clear();
    slot_bow_.clear();
    free_slots_.clear();
    slot_of_.clear();
    accumulator_.clear();
    touched_.clear();
  }

 private:
  struct Posting {
    std::uint32_t slot;
    float weight;
  };

  Options options_;
  std::vector<std::vector<Posting>> postings_;  // by word
  std::vector<KeyframeId> slot_id_;             // invalid_id for a free slot
  std::vector<BowVector> slot_bow_;
  std::vector<std::uint32_t> free_slots_;
  std::unordered_map<KeyframeId, std::uint32_t> slot_of_;
  std::vector<double> accumulator_;  // by slot, all zero between queries
  std::vector<std::uint32_t> touched_;
};

}  // namespace subslam

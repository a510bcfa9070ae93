#pragma once
// BowPlaceRecognizer: the default PlaceRecognizer. It turns a keyframe's descriptors into a
// TF-IDF bag-of-words vector with a shared Vocabulary, ranks stored keyframes through a
// BowDatabase (inverted index) and keeps, per keyframe, the direct index (features grouped by
// vocabulary node) for guided matching: compare only features under the same node.
//
// Scores are DBoW2's L1 score in [0, 1] (or normalized, see Options); distance = 1 - score.
// Thread safety: none (queries reuse buffers); the vocabulary itself may be shared freely.

#include <cmath>
#include <cstddef>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/core/ids.hpp"
#include "subslam/features/features.hpp"
#include "subslam/place/bow_database.hpp"
#include "subslam/place/bow_vector.hpp"
#include "subslam/place/place_recognizer.hpp"
#include "subslam/place/vocabulary.hpp"

namespace subslam {

class BowPlaceRecognizer {
 public:
  struct Options {
    /// Depth below the root of the direct-index nodes (clamped to the vocabulary's depth).
    int direct_index_level = Vocabulary::default_direct_index_level;
    /// See BowDatabase::Options.
    bool normalize_by_best_neighbour = false;
    double min_score = 0.0;

    void validate() const {
      if (direct_index_level < 0)
        throw Error(ErrorKind::invalid_argument,
                    "BowPlaceRecognizer::Options::direct_index_level must be non-negative");
      database().validate();
    }
    BowDatabase::Options database() const { return {normalize_by_best_neighbour, min_score}; }
  };

  explicit BowPlaceRecognizer(std::shared_ptr<const Vocabulary> vocabulary)
      : BowPlaceRecognizer(std::move(vocabulary), Options()) {}
  BowPlaceRecognizer(std::shared_ptr<const Vocabulary> vocabulary, const Options& options)
      : vocabulary_(std::move(vocabulary)), options_(options) {
    if (!vocabulary_ || vocabulary_->empty())
      throw Error(ErrorKind::invalid_argument, "BowPlaceRecognizer needs a non-empty vocabulary");
    options_.validate();
    database_ = BowDatabase(options_.database());
  }

  /// Bag-of-words vector (and direct index) of `features` with this recognizer's vocabulary.
  void transform(const Features& features, BowVector& bow,
                 FeatureVector* direct_index = nullptr) const {
    vocabulary_->transform(features.descriptors, bow, direct_index, options_.direct_index_level);
  }

  /// Stores a keyframe; throws invalid_argument for an id already stored.
  void add(KeyframeId id, const Features& features) {
    BowVector bow;
    FeatureVector direct_index;
    transform(features, bow, &direct_index);
    add(id, std::move(bow), std::move(direct_index));
  }
  /// Stores a keyframe whose vector was computed already (by `transform`).
  void add(KeyframeId id, BowVector bow, FeatureVector direct_index) {
    database_.add(id, std::move(bow));
    direct_index_.insert_or_assign(id, std::move(direct_index));
  }

  std::vector<PlaceCandidate> query(const Features& features, std::size_t k,
                                    KeyframeId newest_allowed) {
    transform(features, query_bow_);
    std::vector<PlaceCandidate> out;
    database_.query(query_bow_, k, newest_allowed, out);
    return out;
  }
  void query(const BowVector& bow, std::size_t k, KeyframeId newest_allowed,
             std::vector<PlaceCandidate>& out) {
    database_.query(bow, k, newest_allowed, out);
  }

  /// Appearance distance 1 - L1 score in [0, 1] (0 = same word distribution); throws for an
  /// unknown id.
  double distance(const Features& features, KeyframeId id) {
    transform(features, query_bow_);
    return distance(query_bow_, id);
  }
  double distance(const BowVector& bow, KeyframeId id) const {
    return 1.0 - database_.score(bow, id);
  }

  /// Forgets a keyframe; returns false when it was not stored.
  bool remove(KeyframeId id) {
    direct_index_.erase(id);
    return database_.remove(id);
  }

  std::size_t size() const { return database_.size(); }
  bool contains(KeyframeId id) const { return database_.contains(id); }
  const BowVector& bow_vector(KeyframeId id) const { return database_.bow_vector(id); }
  /// The stored keyframe's features grouped by vocabulary node (throws for an unknown id).
  const FeatureVector& direct_index(KeyframeId id) const {
    const auto it = direct_index_.find(id);
    if (it == direct_index_.end())
      throw Error(ErrorKind::invalid_argument,
                  "BowPlaceRecognizer: keyframe " + std::to_string(id) + " is not stored");
    return it->second;
  }
  const Vocabulary& vocabulary() const { return *vocabulary_; }
  const std::shared_ptr<const Vocabulary>& shared_vocabulary() const { return vocabulary_; }
  const Options& options() const { return options_; }
  const BowDatabase& database() const { return database_; }

 private:
  std::shared_ptr<const Vocabulary> vocabulary_;
  Options options_;
  BowDatabase database_;
  std::unordered_map<KeyframeId, FeatureVector> direct_index_;
  BowVector query_bow_;
};

static_assert(PlaceRecognizer<BowPlaceRecognizer>);

}  // namespace subslam

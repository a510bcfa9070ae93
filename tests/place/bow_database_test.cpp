// BowDatabase: inverted-index queries agree with a brute-force scan; gap, removal, normalization.
#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "subslam/place/bow_database.hpp"

using namespace subslam;

namespace {

BowVector random_vector(std::mt19937& rng, int words, int vocabulary_size) {
  std::vector<WordId> ids;
  for (int i = 0; i < words; ++i) ids.push_back(static_cast<WordId>(rng() % static_cast<std::uint32_t>(vocabulary_size)));
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  BowVector v;
  double total = 0.0;
  for (const WordId w : ids) {
    const float x = 0.1F + static_cast<float>(rng() % 1000) / 1000.0F;
    v.entries.push_back({w, x});
    total += x;
  }
  for (auto& e : v.entries) e.weight = static_cast<float>(e.weight / total);
  return v;
}

std::vector<PlaceCandidate> brute_force(const std::vector<std::pair<KeyframeId, BowVector>>& stored,
                                        const BowVector& q, std::size_t k, KeyframeId newest) {
  std::vector<PlaceCandidate> all;
  for (const auto& [id, v] : stored) {
    const double s = l1_score(q, v);
    if (id <= newest && s > 0.0) all.push_back({id, s});
  }
  std::sort(all.begin(), all.end(), [](const PlaceCandidate& a, const PlaceCandidate& b) {
    return a.score > b.score || (a.score == b.score && a.id < b.id);
  });
  if (all.size() > k) all.resize(k);
  return all;
}

}  // namespace

TEST_CASE("the inverted index ranks like a brute-force scan and honours newest_allowed") {
  std::mt19937 rng(42);
  BowDatabase db;
  std::vector<std::pair<KeyframeId, BowVector>> stored;
  for (KeyframeId id = 0; id < 300; ++id) {
    stored.emplace_back(id * 3 + 1, random_vector(rng, 60, 2000));
    db.add(id * 3 + 1, stored.back().second);
  }
  CHECK(db.size() == 300);
  for (int t = 0; t < 20; ++t) {
    const BowVector q = random_vector(rng, 60, 2000);
    const KeyframeId newest = static_cast<KeyframeId>(rng() % 1000);
    const auto got = db.query(q, 5, newest);
    const auto want = brute_force(stored, q, 5, newest);
    REQUIRE(got.size() == want.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      CHECK(got[i].id == want[i].id);
      CHECK(got[i].score == doctest::Approx(want[i].score).epsilon(1e-12));
      CHECK(got[i].id <= newest);
    }
  }
  // A stored vector finds itself with score 1.
  const auto self = db.query(stored[17].second, 1, invalid_id<KeyframeId>);
  REQUIRE(self.size() == 1);
  CHECK(self[0].id == stored[17].first);
  CHECK(self[0].score == doctest::Approx(1.0).epsilon(1e-5));
  CHECK(db.score(stored[17].second, stored[17].first) == doctest::Approx(1.0).epsilon(1e-5));
}

TEST_CASE("removal takes a keyframe out of every posting list; ids can come back") {
  std::mt19937 rng(1);
  BowDatabase db;
  std::vector<BowVector> v;
  for (KeyframeId id = 0; id < 50; ++id) {
    v.push_back(random_vector(rng, 40, 300));
    db.add(id, v.back());
  }
  CHECK(db.remove(10));
  CHECK_FALSE(db.remove(10));
  CHECK_FALSE(db.contains(10));
  CHECK(db.size() == 49);
  for (const auto& c : db.query(v[10], 100, invalid_id<KeyframeId>)) CHECK(c.id != 10);
  CHECK_THROWS_AS(db.bow_vector(10), Error);
  db.add(1000, v[10]);  // reuses the free slot
  const auto again = db.query(v[10], 1, invalid_id<KeyframeId>);
  REQUIRE(again.size() == 1);
  CHECK(again[0].id == 1000);
  db.add(10, v[10]);
  CHECK(db.query(v[10], 2, invalid_id<KeyframeId>).size() == 2);
  db.clear();
  CHECK(db.empty());
  CHECK(db.query(v[3], 5, invalid_id<KeyframeId>).empty());
}

TEST_CASE("bad input to the database is refused") {
  BowDatabase db;
  BowVector v;
  v.entries = {{3, 0.5F}, {7, 0.5F}};
  db.add(1, v);
  CHECK_THROWS_AS(db.add(1, v), Error);
  CHECK_THROWS_AS(db.add(invalid_id<KeyframeId>, v), Error);
  BowVector unsorted;
  unsorted.entries = {{7, 0.5F}, {3, 0.5F}};
  CHECK_THROWS_AS(db.add(2, unsorted), Error);
  BowVector zero;
  zero.entries = {{3, 0.0F}};
  CHECK_THROWS_AS(db.add(3, zero), Error);
  BowDatabase::Options bad;
  bad.min_score = -1.0;
  CHECK_THROWS_AS(BowDatabase{bad}, Error);
  // An empty vector is stored but never found.
  db.add(4, BowVector{});
  CHECK(db.size() == 2);
  CHECK(db.query(BowVector{}, 3, invalid_id<KeyframeId>).empty());
}

TEST_CASE("scores can be normalized by the best recent neighbour and thresholded") {
  BowDatabase::Options options;
  options.normalize_by_best_neighbour = true;
  options.min_score = 0.5;
  BowDatabase db(options);
  BowVector old_place, recent, query;
  old_place.entries = {{1, 0.4F}, {2, 0.6F}};
  recent.entries = {{1, 0.8F}, {2, 0.2F}};
  query.entries = {{1, 0.5F}, {2, 0.5F}};
  db.add(0, old_place);   // score 0.4 + 0.5 = 0.9
  db.add(20, recent);     // score 0.5 + 0.2 = 0.7: the neighbour inside the gap
  const auto c = db.query(query, 5, 10);
  REQUIRE(c.size() == 1);
  CHECK(c[0].id == 0);
  CHECK(c[0].score == doctest::Approx(0.9 / 0.7).epsilon(1e-6));
  // Without a neighbour inside the gap the raw score stays.
  const auto raw = db.query(query, 5, 100);
  REQUIRE(raw.size() == 2);
  CHECK(raw[0].score == doctest::Approx(0.9).epsilon(1e-6));
  // min_score drops weak candidates.
  BowVector weak;
  weak.entries = {{2, 1.0F}};
  BowVector q2;
  q2.entries = {{1, 0.9F}, {2, 0.1F}};
  BowDatabase plain(BowDatabase::Options{false, 0.2});
  plain.add(5, weak);
  CHECK(plain.query(q2, 5, 100).empty());
}

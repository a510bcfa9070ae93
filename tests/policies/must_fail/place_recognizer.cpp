// expect: PlaceRecognizer
// A recognizer that cannot forget a keyframe (no remove) is not a PlaceRecognizer.
#include <vector>

#include "subslam/place/place_recognizer.hpp"

struct NotARecognizer {
  void add(subslam::KeyframeId, const subslam::Features&) {}
  std::vector<subslam::PlaceCandidate> query(const subslam::Features&, std::size_t, subslam::KeyframeId) { return {}; }
  double distance(const subslam::Features&, subslam::KeyframeId) { return 1.0; }
  std::size_t size() const { return 0; }
};
template <subslam::PlaceRecognizer P>
void use(P&) {}

int main() {
  NotARecognizer p;
  use(p);
}

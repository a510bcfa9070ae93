// expect: SystemPolicies
// A bundle whose PlaceRecognizer is not one cannot make a System.
#include "subslam/system/system.hpp"

struct NoRecognizer : subslam::DefaultPolicies {
  using PlaceRecognizer = int;
};

int main() { return sizeof(subslam::System<NoRecognizer>); }

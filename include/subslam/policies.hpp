#pragma once
// The policy bundle of a System: which detector, matcher, place recognizer and solver it uses.
// Each member type must satisfy its concept (documented in its own header):
//
//   FeatureDetector   features/feature_detector.hpp     default GridOrbDetector
//   DescriptorMatcher features/descriptor_matcher.hpp   default HammingMatcher
//   PlaceRecognizer   place/place_recognizer.hpp        default BowPlaceRecognizer
//   PoseGraphSolver   solver/pose_graph_solver.hpp      default GaussNewtonSolver<CholmodSupernodal>
//
// Swap one by deriving from the defaults:
//   struct MyPolicies : subslam::DefaultPolicies { using Detector = MyDetector; };
//   subslam::System<MyPolicies> slam(camera, options, place_recognizer);

#include "subslam/features/descriptor_matcher.hpp"
#include "subslam/features/feature_detector.hpp"
#include "subslam/features/grid_orb_detector.hpp"
#include "subslam/features/hamming_matcher.hpp"
#include "subslam/place/bow_place_recognizer.hpp"
#include "subslam/place/place_recognizer.hpp"
#include "subslam/solver/cholmod_supernodal.hpp"
#include "subslam/solver/gauss_newton_solver.hpp"
#include "subslam/solver/pose_graph_solver.hpp"

namespace subslam {

struct DefaultPolicies {
  using Detector = GridOrbDetector;
  using Matcher = HammingMatcher;
  using PlaceRecognizer = BowPlaceRecognizer;
  using Solver = GaussNewtonSolver<CholmodSupernodal>;
};

/// A policy bundle whose four member types satisfy their concepts.
template <class P>
concept SystemPolicies = FeatureDetector<typename P::Detector> &&
                         DescriptorMatcher<typename P::Matcher> &&
                         PlaceRecognizer<typename P::PlaceRecognizer> &&
                         PoseGraphSolver<typename P::Solver>;

}  // namespace subslam

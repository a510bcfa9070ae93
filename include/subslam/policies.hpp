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
//
// Descriptors are the policies' business: a detector that declares its DescriptorType and a
// matcher that declares the DescriptorKind it compares must agree (checked at compile time),
// and a vocabulary must be trained for the detector's descriptors (checked when the System is
// built). Binary descriptors go with HammingMatcher, real ones (SIFT) with L2Matcher.
// See docs/policies.md.

#include <concepts>
#include <string>

#include "subslam/core/error.hpp"
#include "subslam/features/descriptor.hpp"
#include "subslam/features/descriptor_matcher.hpp"
#include "subslam/features/feature_detector.hpp"
#include "subslam/features/grid_orb_detector.hpp"
#include "subslam/features/hamming_matcher.hpp"
#include "subslam/features/l2_matcher.hpp"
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

/// A policy bundle whose four member types satisfy their concepts and can be moved into the
/// System that owns them (a solver holding a non-movable factorization, e.g. EigenLDLT, goes
/// behind a std::unique_ptr).
template <class P>
concept SystemPolicies = FeatureDetector<typename P::Detector> &&
                         DescriptorMatcher<typename P::Matcher> &&
                         PlaceRecognizer<typename P::PlaceRecognizer> &&
                         PoseGraphSolver<typename P::Solver> &&
                         std::move_constructible<typename P::Detector> &&
                         std::move_constructible<typename P::Matcher> &&
                         std::move_constructible<typename P::PlaceRecognizer> &&
                         std::move_constructible<typename P::Solver>;

/// Whether the bundle's Detector makes the kind of descriptors its Matcher compares (true when
/// either does not declare it).
template <class P>
constexpr bool descriptors_agree() {
  constexpr auto type = declared_descriptor_type<typename P::Detector>();
  constexpr auto kind = declared_descriptor_kind<typename P::Matcher>();
  if constexpr (type.has_value() && kind.has_value())
    return type->kind == *kind;
  else
    return true;
}

/// The member types of a class that owns a policy bundle (System, Relocalizer), and the
/// compile-time check that the bundle's descriptors agree. The owner derives from it and names
/// the types in its own scope with one using-declaration (a dependent base's members are not
/// found otherwise). The diagnostic names the owner in its "required from 'class …'" line.
template <class Policies>
struct PolicyTypes {
  using Detector = typename Policies::Detector;
  using Matcher = typename Policies::Matcher;
  using PlaceRecognizer = typename Policies::PlaceRecognizer;
  using Solver = typename Policies::Solver;
  static_assert(descriptors_agree<Policies>(),
                "the policies' Detector makes descriptors of another kind than its Matcher "
                "compares (binary descriptors need a Hamming matcher, real ones an L2 matcher)");
};

namespace detail {

/// Throws Error(invalid_argument) naming `who` when the place recognizer's vocabulary is for
/// other descriptors than the ones the Detector declares.
template <class Detector, class Recognizer>
void check_vocabulary_descriptors(const Recognizer& place, const char* who) {
  constexpr auto type = declared_descriptor_type<Detector>();
  if constexpr (type.has_value() && requires { place.vocabulary().descriptor_type(); }) {
    const DescriptorType vocabulary = place.vocabulary().descriptor_type();
    if (vocabulary != *type)
      throw Error(ErrorKind::invalid_argument,
                  std::string(who) + ": the detector makes " + type->to_string() +
                      " descriptors but the vocabulary is for " + vocabulary.to_string() +
                      " ones (train a vocabulary for this detector)");
  }
}

}  // namespace detail

}  // namespace subslam

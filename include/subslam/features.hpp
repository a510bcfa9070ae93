#pragma once
// features/: the visual front-end — detector, matcher and two-view geometry policies.

#include "subslam/features/descriptor.hpp"
#include "subslam/features/descriptor_distance.hpp"
#include "subslam/features/descriptor_matcher.hpp"
#include "subslam/features/feature_detector.hpp"
#include "subslam/features/features.hpp"
#include "subslam/features/grid_orb_detector.hpp"
#include "subslam/features/hamming_matcher.hpp"
#include "subslam/features/l2_matcher.hpp"
#include "subslam/features/match.hpp"
#include "subslam/features/projection_search.hpp"
#include "subslam/features/two_view.hpp"

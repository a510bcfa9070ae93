#pragma once
// subslam: header-only monocular visual SLAM on a submap pose graph.
// Including this header brings in every module; each module header also stands alone.

#include "subslam/core.hpp"
#include "subslam/graph.hpp"
#include "subslam/solver.hpp"
#include "subslam/features.hpp"
#include "subslam/place.hpp"
#include "subslam/io.hpp"
#include "subslam/eval.hpp"
#include "subslam/sim.hpp"
#include "subslam/system.hpp"

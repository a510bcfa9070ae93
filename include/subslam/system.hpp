#pragma once
// system/: the SLAM system — keyframes, tracking and loop edges, submaps, optimization
// scheduling, end-condition — and its options; optical-flow odometry;
// maps (save/load, continuation, the viewer's input) and the relocalizer.

#include "subslam/policies.hpp"
#include "subslam/system/end_condition.hpp"
#include "subslam/system/flow_odometry.hpp"
#include "subslam/system/frame_result.hpp"
#include "subslam/system/keyframe.hpp"
#include "subslam/system/local_map.hpp"
#include "subslam/system/map.hpp"
#include "subslam/system/map_file.hpp"
#include "subslam/system/map_view.hpp"
#include "subslam/system/options.hpp"
#include "subslam/system/options_yaml.hpp"
#include "subslam/system/relocalizer.hpp"
#include "subslam/system/scale.hpp"
#include "subslam/system/system.hpp"

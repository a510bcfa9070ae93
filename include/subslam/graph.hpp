#pragma once
// graph/: the submap pose graph.

#include "subslam/graph/pose_graph.hpp"

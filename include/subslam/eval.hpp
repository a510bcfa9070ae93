#pragma once
// eval/: timestamp association, Umeyama alignment, ATE, orientation error, RPE, the trajectory
// report that gathers them, run statistics, trajectory plots, Graphviz export.

#include "subslam/eval/associate.hpp"
#include "subslam/eval/ate.hpp"
#include "subslam/eval/graph_dot.hpp"
#include "subslam/eval/orientation.hpp"
#include "subslam/eval/plot.hpp"
#include "subslam/eval/rpe.hpp"
#include "subslam/eval/statistics.hpp"
#include "subslam/eval/trajectory_report.hpp"
#include "subslam/eval/umeyama.hpp"

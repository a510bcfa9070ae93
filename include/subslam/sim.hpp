#pragma once
// sim/: synthetic scenes with exact ground truth — a textured room, a ray-casting renderer and
// camera trajectories for whole sequences (loops, lost segments, occluders).

#include "subslam/sim/renderer.hpp"
#include "subslam/sim/scene.hpp"
#include "subslam/sim/texture.hpp"
#include "subslam/sim/trajectory.hpp"

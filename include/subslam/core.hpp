#pragma once
// core/: Lie groups, camera model, errors, logging, assertions, ids.

#include "subslam/core/assert.hpp"
#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/core/ids.hpp"
#include "subslam/core/log.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/so3.hpp"
#include "subslam/core/types.hpp"
#include "subslam/version.hpp"

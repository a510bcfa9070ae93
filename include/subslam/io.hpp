#pragma once
// io/: datasets (TUM RGB-D, EuRoC, KITTI odometry, image folders), trajectories (TUM, KITTI,
// EuRoC csv), camera and parameter YAML (ORB-SLAM keys), images and their prefetching,
// video files and cameras, and the self-contained HTML map viewer.

#include "subslam/io/camera_yaml.hpp"
#include "subslam/io/euroc_dataset.hpp"
#include "subslam/io/g2o.hpp"
#include "subslam/io/image.hpp"
#include "subslam/io/image_folder.hpp"
#include "subslam/io/kitti_dataset.hpp"
#include "subslam/io/map_viewer.hpp"
#include "subslam/io/prefetch.hpp"
#include "subslam/io/sequence.hpp"
#include "subslam/io/sequence_data.hpp"
#include "subslam/io/text.hpp"
#include "subslam/io/trajectory.hpp"
#include "subslam/io/tum_dataset.hpp"
#include "subslam/io/video_source.hpp"
#include "subslam/io/yaml_config.hpp"

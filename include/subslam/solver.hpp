#pragma once
// solver/: the PoseGraphSolver concept, Gauss–Newton / Levenberg–Marquardt with switchable
// constraints or Dynamic Covariance Scaling, linear-solver policies, chordal initialization.

#include "subslam/solver/blas_threads.hpp"
#include "subslam/solver/bundle_adjustment.hpp"
#include "subslam/solver/chordal_initialization.hpp"
#include "subslam/solver/cholmod_supernodal.hpp"
#include "subslam/solver/dynamic_covariance_scaling.hpp"
#include "subslam/solver/edge_error.hpp"
#include "subslam/solver/eigen_ldlt.hpp"
#include "subslam/solver/gauss_newton_solver.hpp"
#include "subslam/solver/linear_solver.hpp"
#include "subslam/solver/planar_edge_error.hpp"
#include "subslam/solver/pose_graph_solver.hpp"
#include "subslam/solver/pose_refinement.hpp"
#include "subslam/solver/switch_prior.hpp"

// Uses subslam the way an outside project would, and checks a result so that a broken
// install cannot pass by compiling alone.
#include <cmath>
#include <cstdio>

#ifdef SUBSLAM_CONSUMER_SINGLE_HEADER
#include "subslam/subslam.hpp"
#else
#include <subslam/subslam.hpp>
#endif

int main() {
  subslam::Vector6 xi;
  xi << 0.3, -0.2, 1.5, 0.4, -0.7, 0.2;
  const subslam::SE3 x = subslam::SE3::exp(xi);
  const double error = (x.log() - xi).norm();
  const subslam::SE3 identity = x * x.inverse();
  const double drift = (identity.matrix() - subslam::Matrix4::Identity()).norm();
  std::printf("subslam %s consumer: log error %.3g, X*X^-1 drift %.3g\n",
              subslam::version_string, error, drift);
  return (error < 1e-12 && drift < 1e-12) ? 0 : 1;
}

#pragma once
// Camera trajectories for synthetic sequences (poses camera-to-world, camera z forward, x right,
// y down, in make_room's world: z up), and a sequence description that marks stretches of
// frames as textureless (to force a lost segment) or occluded.

#include <cmath>
#include <string>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/sim/renderer.hpp"

namespace subslam::sim {

/// The camera at `position` looking along `forward` (world), its y axis pointing down (−z).
inline SE3 look_along(const Vector3& position, const Vector3& forward) {
  const Vector3 z = forward.normalized();
  Vector3 x = z.cross(Vector3::UnitZ());
  if (x.norm() < 1e-9)
    throw Error(ErrorKind::invalid_argument, "look_along: forward must not be vertical");
  x.normalize();
  const Vector3 y = z.cross(x);
  Matrix3 r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return SE3(r, position);
}

enum class LoopLook { outward, inward, forward };

struct LoopOptions {
  Vector3 centre{0.0, 0.0, 1.5};
  double radius_x = 2.0, radius_y = 1.5;  ///< the ellipse
  int frames_per_lap = 100;
  double laps = 2.0;               ///< frames = round(frames_per_lap · laps); lap 2 revisits lap 1
  LoopLook look = LoopLook::outward;
  double height_wave = 0.1;        ///< metres of up-down motion per lap (not a planar trajectory)

  void validate() const {
    if (!centre.allFinite() || !(radius_x > 0.0) || !(radius_y > 0.0))
      throw Error(ErrorKind::invalid_argument, "LoopOptions: radii must be positive");
    if (frames_per_lap < 4) throw Error(ErrorKind::invalid_argument, "LoopOptions: frames_per_lap must be at least 4");
    if (!(laps > 0.0) || laps > 1000.0) throw Error(ErrorKind::invalid_argument, "LoopOptions: laps must be in (0, 1000]");
  }
};

/// Poses around an ellipse; frame k + frames_per_lap returns to frame k's pose.
inline std::vector<SE3> loop_trajectory(const LoopOptions& options = {}) {
  options.validate();
  const int frames = static_cast<int>(std::lround(options.frames_per_lap * options.laps));
  std::vector<SE3> poses;
  poses.reserve(static_cast<std::size_t>(frames));
  constexpr double kTwoPi = 6.283185307179586;
  for (int k = 0; k < frames; ++k) {
    const double phase = kTwoPi * k / options.frames_per_lap;
    const Vector3 position = options.centre + Vector3(options.radius_x * std::cos(phase),
                                                      options.radius_y * std::sin(phase),
                                                      options.height_wave * std::sin(2.0 * phase));
    const Vector3 tangent(-options.radius_x * std::sin(phase), options.radius_y * std::cos(phase), 0.0);
    const Vector3 outward(options.radius_y * std::cos(phase), options.radius_x * std::sin(phase), 0.0);
    const Vector3 forward = options.look == LoopLook::outward  ? outward
                            : options.look == LoopLook::inward ? Vector3(-outward)
                                                               : tangent;
    poses.push_back(look_along(position, forward));
  }
  return poses;
}

/// Frames [first, last).
struct FrameRange {
  int first = 0, last = 0;
  bool contains(int frame) const { return frame >= first && frame < last; }
};

/// A whole synthetic sequence: poses plus the frames that are textureless, occluded or have a
/// brightness change; `options_for(k)` gives the RenderOptions of frame k.
struct Sequence {
  std::vector<SE3> poses;
  double fps = 10.0;
  std::vector<FrameRange> textureless;  ///< lost segments
  std::vector<FrameRange> occluded;     ///< a flat panel sweeps across the view
  std::vector<FrameRange> bright;       ///< gain 1.4 (a light switched on)
  double noise_sigma = 1.0;
  bool motion_blur = false;             ///< blur from the previous frame's pose

  double timestamp(int frame) const { return frame / fps; }

  RenderOptions options_for(int frame) const {
    if (frame < 0 || frame >= static_cast<int>(poses.size()))
      throw Error(ErrorKind::invalid_argument, "Sequence::options_for: frame " + std::to_string(frame) +
                                                   " outside [0, " + std::to_string(poses.size()) + ")");
    RenderOptions options;
    options.noise_sigma = noise_sigma;
    options.noise_seed = static_cast<std::uint64_t>(frame) + 1;
    for (const FrameRange& range : textureless) options.textureless |= range.contains(frame);
    for (const FrameRange& range : bright)
      if (range.contains(frame)) options.gain = 1.4;
    for (const FrameRange& range : occluded) {
      if (!range.contains(frame)) continue;
      const double progress = double(frame - range.first) / std::max(1, range.last - range.first - 1);
      options.occluders.push_back(panel_in_front(poses[static_cast<std::size_t>(frame)], 0.8, 0.5, 1.2,
                                                 -0.8 + 1.6 * progress));
    }
    if (motion_blur && frame > 0) options.blur_from = poses[static_cast<std::size_t>(frame) - 1];
    return options;
  }
};

}  // namespace subslam::sim

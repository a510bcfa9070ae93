#pragma once
// What `System::process` says about one frame.

#include <cstddef>
#include <string_view>

#include "subslam/core/ids.hpp"
#include "subslam/core/se3.hpp"

namespace subslam {

enum class FrameStatus {
  tracked,         ///< pose from the last keyframe; not a keyframe
  keyframe,        ///< a new keyframe with a tracking edge (and maybe loop edges)
  relocalized,     ///< a keyframe without a tracking edge, attached by loop edges only
  new_submap,      ///< lost: the first keyframe of a new submap, at the origin
  first_frame,     ///< the very first keyframe
  invalid_input,   ///< the image or timestamp was refused; nothing changed
};

constexpr std::string_view to_string(FrameStatus status) noexcept {
  switch (status) {
    case FrameStatus::tracked: return "tracked";
    case FrameStatus::keyframe: return "keyframe";
    case FrameStatus::relocalized: return "relocalized";
    case FrameStatus::new_submap: return "new_submap";
    case FrameStatus::first_frame: return "first_frame";
    case FrameStatus::invalid_input: return "invalid_input";
  }
  return "unknown";
}

struct FrameResult {
  FrameId frame = invalid_id<FrameId>;
  FrameStatus status = FrameStatus::invalid_input;
  bool is_keyframe = false;
  KeyframeId keyframe = invalid_id<KeyframeId>;   ///< the new keyframe, or the reference keyframe
  SubmapId submap = invalid_id<SubmapId>;
  bool tracking_edge = false;
  std::size_t loops_tried = 0;
  std::size_t loops_accepted = 0;
  int inliers = 0;  ///< s of the tracking estimate (0 when none)
  SE3 pose;         ///< camera-to-world estimate at the time of processing
  std::string_view message;  ///< why an input was refused (static text)
};

}  // namespace subslam

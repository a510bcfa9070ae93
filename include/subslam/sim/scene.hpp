#pragma once
// A scene of textured rectangles in the world, and the default one: a box-shaped room.
//
// World frame of make_room: x to the right, y forward, z up; the floor is z = 0, the room is
// centred on x = y = 0. Each plane has its own texture (procedural from a seed, or an image the
// user gives), mapped at `texels_per_meter`, so every place in the room looks different.

#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "subslam/core/error.hpp"
#include "subslam/core/types.hpp"
#include "subslam/sim/texture.hpp"

namespace subslam::sim {

/// The rectangle origin + s·u_axis + t·v_axis, s ∈ [0, width], t ∈ [0, height] (metres).
struct Plane {
  Vector3 origin = Vector3::Zero();
  Vector3 u_axis = Vector3::UnitX();  ///< unit, orthogonal to v_axis
  Vector3 v_axis = Vector3::UnitY();
  double width = 1.0, height = 1.0;
  int texture = -1;               ///< index into Scene::textures(); -1: flat `flat_value`
  double texels_per_meter = 128;  ///< texture scale; the texture tiles if the plane is larger
  std::uint8_t flat_value = 128;

  Vector3 normal() const { return u_axis.cross(v_axis); }
};

class Scene {
 public:
  /// A gray texture (color is converted); throws Error(invalid_argument) on an empty image or
  /// one that is not 8-bit.
  int add_texture(const cv::Mat& image) {
    if (image.empty()) throw Error(ErrorKind::invalid_argument, "Scene::add_texture: the image is empty");
    if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 && image.channels() != 4))
      throw Error(ErrorKind::invalid_argument,
                  "Scene::add_texture: expects an 8-bit gray or color image, got " +
                      cv::typeToString(image.type()));
    cv::Mat gray;
    if (image.channels() == 1) gray = image.clone();
    else cv::cvtColor(image, gray, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    // Mip levels (Gaussian pyramid) so that distant surfaces are sampled without aliasing.
    std::vector<cv::Mat> levels{gray};
    while (levels.back().cols > 8 && levels.back().rows > 8) {
      cv::Mat next;
      cv::pyrDown(levels.back(), next);
      levels.push_back(next);
    }
    textures_.push_back(std::move(levels));
    return static_cast<int>(textures_.size()) - 1;
  }

  /// Adds a plane; throws Error(invalid_argument) for non-orthonormal axes, a non-positive size
  /// or an unknown texture.
  void add_plane(const Plane& plane) {
    auto fail = [](const std::string& what) {
      throw Error(ErrorKind::invalid_argument, "Scene::add_plane: " + what);
    };
    if (!plane.origin.allFinite() || !plane.u_axis.allFinite() || !plane.v_axis.allFinite())
      fail("non-finite geometry");
    if (std::abs(plane.u_axis.norm() - 1.0) > 1e-6 || std::abs(plane.v_axis.norm() - 1.0) > 1e-6 ||
        std::abs(plane.u_axis.dot(plane.v_axis)) > 1e-6)
      fail("u_axis and v_axis must be orthonormal");
    if (!(plane.width > 0.0) || !(plane.height > 0.0)) fail("width and height must be positive");
    if (!(plane.texels_per_meter > 0.0)) fail("texels_per_meter must be positive");
    if (plane.texture >= static_cast<int>(textures_.size())) fail("unknown texture index");
    planes_.push_back(plane);
  }

  const std::vector<Plane>& planes() const { return planes_; }
  /// Mip levels of texture `index` (level 0 is the image).
  const std::vector<cv::Mat>& texture_levels(int index) const {
    return textures_.at(static_cast<std::size_t>(index));
  }
  int texture_count() const { return static_cast<int>(textures_.size()); }

 private:
  std::vector<Plane> planes_;
  std::vector<std::vector<cv::Mat>> textures_;
};

struct RoomOptions {
  double width = 8.0;   ///< along x
  double depth = 6.0;   ///< along y
  double height = 3.0;  ///< along z
  double texels_per_meter = 128;
  std::uint64_t seed = 1;
  bool textureless_walls = false;  ///< walls flat gray (floor and ceiling keep their texture)
  /// Images for the six surfaces (walls x−, x+, y−, y+, floor, ceiling), used in turn instead
  /// of procedural textures when not empty.
  std::vector<cv::Mat> images;

  void validate() const {
    if (!(width > 0.0 && depth > 0.0 && height > 0.0) || !std::isfinite(width + depth + height))
      throw Error(ErrorKind::invalid_argument, "RoomOptions: sizes must be finite and positive");
    if (!(texels_per_meter > 0.0) || texels_per_meter > 2000.0)
      throw Error(ErrorKind::invalid_argument, "RoomOptions: texels_per_meter must be in (0, 2000]");
  }
};

/// Four walls, a floor and a ceiling, every one with its own texture.
inline Scene make_room(const RoomOptions& options = {}) {
  options.validate();
  Scene scene;
  const double hx = options.width / 2, hy = options.depth / 2, h = options.height;
  // Axes chosen so that each normal (u × v) points into the room.
  const Plane surfaces[] = {
      {{-hx, -hy, 0}, Vector3::UnitY(), Vector3::UnitZ(), options.depth, h},      // x = −hx
      {{hx, hy, 0}, -Vector3::UnitY(), Vector3::UnitZ(), options.depth, h},       // x = +hx
      {{hx, -hy, 0}, -Vector3::UnitX(), Vector3::UnitZ(), options.width, h},      // y = −hy
      {{-hx, hy, 0}, Vector3::UnitX(), Vector3::UnitZ(), options.width, h},       // y = +hy
      {{-hx, -hy, 0}, Vector3::UnitX(), Vector3::UnitY(), options.width, options.depth},  // floor
      {{-hx, hy, h}, Vector3::UnitX(), -Vector3::UnitY(), options.width, options.depth},  // ceiling
  };
  for (int i = 0; i < 6; ++i) {
    Plane plane = surfaces[i];
    plane.texels_per_meter = options.texels_per_meter;
    const bool wall = i < 4;
    if (!(wall && options.textureless_walls)) {
      if (!options.images.empty()) {
        plane.texture = scene.add_texture(options.images[static_cast<std::size_t>(i) % options.images.size()]);
        // Stretch the image over the whole surface.
        const cv::Mat& image = scene.texture_levels(plane.texture).front();
        plane.texels_per_meter = std::min(image.cols / plane.width, image.rows / plane.height);
      } else {
        plane.texture = scene.add_texture(procedural_texture(
            static_cast<int>(std::ceil(plane.width * plane.texels_per_meter)),
            static_cast<int>(std::ceil(plane.height * plane.texels_per_meter)),
            options.seed * 7919u + static_cast<std::uint64_t>(i)));
      }
    } else {
      plane.flat_value = 150;
    }
    scene.add_plane(plane);
  }
  return scene;
}

}  // namespace subslam::sim

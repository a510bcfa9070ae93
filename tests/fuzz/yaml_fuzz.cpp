// Parameter YAML (io/yaml_config.hpp's own parser of the ORB-SLAM/ASL subset): the camera keys
// (ORB-SLAM names), an ASL sensor.yaml and the System.* options, all from the same input.
#include "fuzz_support.hpp"
#include "subslam/io/camera_yaml.hpp"
#include "subslam/io/euroc_dataset.hpp"
#include "subslam/io/yaml_config.hpp"
#include "subslam/system/options_yaml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = subslam::fuzz::write_input(data, size, "input.yaml");
  using subslam::fuzz::accepts;
  accepts([&] { subslam::load_camera_settings(path); });
  accepts([&] { subslam::read_euroc_sensor_yaml(path); });
  accepts([&] {
    subslam::SystemOptions options;
    subslam::load_system_options(path, options);
  });
  return 0;
}

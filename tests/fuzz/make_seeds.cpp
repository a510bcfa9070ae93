// Writes the binary seeds of corpus/vocabulary, corpus/image and corpus/map_file (the text
// seeds are excerpts and hand-written files). Built and run by hand, from the repository root
// (the map seed is mapped from the bundled data/tum_fr3_cabinet_sub58):
//   g++ -std=c++20 -O1 -Iinclude -isystem /usr/include/eigen3 -isystem /usr/include/opencv4 \
//       -isystem /usr/include/suitesparse tests/fuzz/make_seeds.cpp $(pkg-config --libs opencv4) \
//       -lcholmod -o /tmp/make_seeds && /tmp/make_seeds tests/fuzz/corpus
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>

#include "subslam/io/sequence.hpp"
#include "subslam/place/default_vocabulary.hpp"
#include "subslam/place/vocabulary.hpp"
#include "subslam/system.hpp"

namespace {

/// A real map kept small: the first frames of the bundled cabinet sequence, each keyframe cut
/// to its first few features (points and landmarks with them), one keyframe image (a uniform
/// one, so that its PNG is tiny). Every section of the format is present.
subslam::Map small_map() {
  using namespace subslam;
  const auto vocabulary =
      std::make_shared<const Vocabulary>(Vocabulary::load("data/vocabulary/orb_k10_l5.ssvoc"));
  const Sequence cabinet = Sequence::open(DatasetKind::tum, "data/tum_fr3_cabinet_sub58");
  SystemOptions options;
  options.synchronous = true;
  options.keep_keyframe_images = true;
  System<DefaultPolicies> slam(*cabinet.camera(), options, BowPlaceRecognizer(vocabulary));
  for (std::size_t i = 0; i < 8; ++i) slam.process(cabinet.load_gray(i), cabinet.frames()[i].timestamp);
  slam.finish();
  Map map = slam.export_map();
  constexpr std::size_t kept = 6;
  for (Keyframe& kf : map.keyframes) {
    Features& f = kf.features;
    const std::size_t n = std::min(kept, f.size());
    f.keypoints.resize(n);
    f.descriptors = f.descriptors.rowRange(0, static_cast<int>(n)).clone();
    f.undistorted.resize(n);
    f.normalized.resize(n);
    kf.points.resize(n);
    kf.landmarks.resize(n);
    kf.image.release();
  }
  if (!map.keyframes.empty())
    map.keyframes[0].image = cv::Mat(map.camera.height(), map.camera.width(), CV_8UC1, cv::Scalar(128));
  if (map.frames.size() > 4) map.frames.resize(4);
  return map;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seeds CORPUS_FOLDER\n");
    return 2;
  }
  const std::filesystem::path corpus = argv[1];
  std::mt19937 rng(5);
  // Vocabularies: k = 3, L = 2 over random descriptors of 32 bytes (ORB) and 5 bytes (padding
  // path). The harness's first byte: 1 = fix the hash (reach the structure checks), 0 = as is.
  for (const int bytes : {32, 5}) {
    std::vector<cv::Mat> images;
    for (int i = 0; i < 3; ++i) {
      cv::Mat d(30, bytes, CV_8UC1);
      cv::randu(d, 0, 256);
      images.push_back(d);
    }
    subslam::TrainOptions options;
    options.branching = 3;
    options.depth = 2;
    const auto v = subslam::Vocabulary::train(images, options);
    const auto saved = corpus / "vocabulary" / "saved.tmp";
    v.save(saved);
    std::ifstream in(saved, std::ios::binary);
    const std::vector<char> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::filesystem::remove(saved);
    for (const std::uint8_t control : {0, 1}) {
      std::ofstream out(corpus / "vocabulary" /
                            ("k3_l2_b" + std::to_string(bytes) + "_fix" + std::to_string(control) + ".bin"),
                        std::ios::binary);
      out.put(static_cast<char>(control));
      out.write(file.data(), static_cast<std::streamsize>(file.size()));
    }
  }
  // Images of 64x48 (the harness's expected size) and one of another size, in each format the
  // sequence readers list.
  cv::Mat gray(48, 64, CV_8UC1), color(48, 64, CV_8UC3), small(12, 16, CV_8UC1);
  cv::randu(gray, 0, 256);
  cv::randu(color, 0, 256);
  cv::randu(small, 0, 256);
  for (const char* ext : {".png", ".jpg", ".bmp", ".pgm", ".tif"})
    cv::imwrite((corpus / "image" / (std::string("gray64x48") + ext)).string(), gray);
  cv::imwrite((corpus / "image" / "color64x48.png").string(), color);
  cv::imwrite((corpus / "image" / "color64x48.jpg").string(), color);
  cv::imwrite((corpus / "image" / "gray16x12.png").string(), small);
  // Maps: the harness's first byte, 1 = fix the header's size and hash, 0 = as is.
  const std::vector<std::uint8_t> map = subslam::serialize_map(small_map());
  for (const std::uint8_t control : {0, 1}) {
    std::ofstream out(corpus / "map_file" / ("cabinet8_small_fix" + std::to_string(control) + ".bin"),
                      std::ios::binary);
    out.put(static_cast<char>(control));
    out.write(reinterpret_cast<const char*>(map.data()), static_cast<std::streamsize>(map.size()));
  }
  return 0;
}

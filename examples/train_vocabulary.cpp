// subslam_train_vocabulary: trains a bag-of-words vocabulary from images.
//
//   subslam_train_vocabulary --out FILE [--branching 10] [--depth 5] [--features 500]
//                            [--iterations 20] [--seed 1] [--every N] INPUT...
//
// INPUT is an image folder (searched recursively, files in name order) or a list file: a TUM
// rgb.txt ("timestamp path"), an EuRoC data.csv ("timestamp,file" below data/) or a plain list,
// one image per line, paths relative to the list's folder; '#' starts a comment. --every N keeps
// every N-th image of each input. Deterministic for the same inputs and seed.

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "common/image_list.hpp"
#include "subslam/core/error.hpp"
#include "subslam/place/vocabulary.hpp"

namespace fs = std::filesystem;

namespace {

// The one place that turns an image into descriptors; swap in the library's detector here when
// the vocabulary should match it exactly (its descriptors are bit-compatible with cv::ORB).
cv::Mat extract_descriptors(const cv::Mat& gray, int features) {
  static const cv::Ptr<cv::ORB> orb = cv::ORB::create(features);
  orb->setMaxFeatures(features);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  orb->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
  return descriptors;
}

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s --out FILE [--branching K] [--depth L] [--features N] [--iterations I]\n"
               "          [--seed S] [--every N] INPUT...\n"
               "INPUT: an image folder (recursive) or a list file (TUM rgb.txt, EuRoC data.csv,\n"
               "one path per line)\n",
               argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path out;
  subslam::TrainOptions options;
  int features = 500;
  int every = 1;
  std::vector<fs::path> inputs;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw subslam::Error(subslam::ErrorKind::invalid_argument, arg + " needs a value");
        return argv[++i];
      };
      if (arg == "--out") out = value();
      else if (arg == "--branching") options.branching = std::stoi(value());
      else if (arg == "--depth") options.depth = std::stoi(value());
      else if (arg == "--features") features = std::stoi(value());
      else if (arg == "--iterations") options.max_iterations = std::stoi(value());
      else if (arg == "--seed") options.seed = std::stoull(value());
      else if (arg == "--every") every = std::stoi(value());
      else if (arg == "--help" || arg == "-h") return usage(argv[0]);
      else if (!arg.empty() && arg[0] == '-') {
        std::fprintf(stderr, "unknown option %s\n", arg.c_str());
        return usage(argv[0]);
      } else inputs.emplace_back(arg);
    }
    if (out.empty() || inputs.empty()) return usage(argv[0]);
    if (features < 1 || every < 1)
      throw subslam::Error(subslam::ErrorKind::invalid_argument, "--features and --every must be positive");
    options.validate();

    std::vector<fs::path> images;
    for (const auto& input : inputs) {
      const auto found = subslam::examples::images_of(input);
      for (std::size_t i = 0; i < found.size(); i += static_cast<std::size_t>(every)) images.push_back(found[i]);
    }
    if (images.empty()) throw subslam::Error(subslam::ErrorKind::invalid_argument, "no images found in the inputs");

    const auto start = std::chrono::steady_clock::now();
    auto seconds = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    std::vector<cv::Mat> descriptors;
    std::size_t total = 0;
    for (std::size_t i = 0; i < images.size(); ++i) {
      const cv::Mat gray = cv::imread(images[i].string(), cv::IMREAD_GRAYSCALE);
      if (gray.empty())
        throw subslam::Error(subslam::ErrorKind::io, images[i].string(), "cannot read the image");
      descriptors.push_back(extract_descriptors(gray, features));
      total += static_cast<std::size_t>(descriptors.back().rows);
      if ((i + 1) % 25 == 0 || i + 1 == images.size())
        std::printf("extract: %zu/%zu images, %zu descriptors, %.1f s\n", i + 1, images.size(), total,
                    seconds());
      std::fflush(stdout);
    }
    options.progress = [&](std::size_t done, std::size_t all) {
      std::printf("cluster: %zu/%zu descriptors in finished top-level branches, %.1f s\n", done, all,
                  seconds());
      std::fflush(stdout);
    };
    const subslam::Vocabulary vocabulary = subslam::Vocabulary::train(descriptors, options);
    vocabulary.save(out);
    std::printf(
        "wrote %s: k = %d, L = %d, %zu nodes, %zu words, %zu images, %zu descriptors, "
        "checksum %016llx, %.1f s\n",
        out.string().c_str(), vocabulary.branching(), vocabulary.depth(), vocabulary.num_nodes(),
        vocabulary.num_words(), images.size(), total,
        static_cast<unsigned long long>(vocabulary.checksum()), seconds());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "subslam_train_vocabulary: %s\n", e.what());
    return 1;
  }
}

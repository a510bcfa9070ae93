// Dataset readers (TUM, EuRoC, KITTI, image folder) on the shared subsets and on tiny layouts
// written here, and the errors of broken layouts.
#include <doctest/doctest.h>

#include <string>

#include "io/test_files.hpp"
#include "subslam/io/sequence.hpp"
#include "support/data.hpp"

using namespace subslam;
using subslam::test::error_of;
using subslam::test::write_image;
using subslam::test::write_text;

namespace {

const char* const camera_64x48 =
    "%YAML:1.0\nCamera.fx: 50.0\nCamera.fy: 50.0\nCamera.cx: 31.5\nCamera.cy: 23.5\n"
    "Camera.k1: 0.0\nCamera.k2: 0.0\nCamera.p1: 0.0\nCamera.p2: 0.0\n"
    "Camera.width: 64\nCamera.height: 48\nCamera.fps: 10.0\n";

/// A 3-frame TUM folder: 64×48 color JPEGs, ground truth, optional camera.yaml.
std::filesystem::path make_tum(const std::string& name, bool with_camera) {
  const auto dir = test::scratch_dir(name);
  std::string list = "# timestamp filename\n", gt = "# timestamp tx ty tz qx qy qz qw\n";
  for (int i = 0; i < 3; ++i) {
    const std::string t = std::to_string(100.0 + 0.1 * i);
    write_image(dir / "rgb" / (t + ".png"), 64, 48, i, CV_8UC3);
    list += t + " rgb/" + t + ".png\n";
    gt += t + " " + std::to_string(i) + " 0 0 0 0 0 1\n";
  }
  write_text(dir / "rgb.txt", list);
  write_text(dir / "groundtruth.txt", gt);
  if (with_camera) write_text(dir / "camera.yaml", camera_64x48);
  return dir;
}

}  // namespace

TEST_CASE("parse_dataset_kind and detect_dataset_kind") {
  CHECK(parse_dataset_kind("tum") == DatasetKind::tum);
  CHECK(parse_dataset_kind("euroc") == DatasetKind::euroc);
  CHECK(parse_dataset_kind("kitti") == DatasetKind::kitti);
  CHECK(parse_dataset_kind("folder") == DatasetKind::folder);
  CHECK(parse_dataset_kind("video") == DatasetKind::video);
  CHECK(parse_dataset_kind("camera") == DatasetKind::camera);
  CHECK_THROWS_WITH_AS((void)parse_dataset_kind("TUM "),
                       doctest::Contains("expected tum, euroc, kitti, folder, video or camera"), Error);
  CHECK_THROWS_WITH_AS((void)Sequence::open(DatasetKind::video, "clip.avi"),
                       doctest::Contains("VideoSource"), Error);
  CHECK(detect_dataset_kind(make_tum("io_detect_tum", false)) == DatasetKind::tum);
  CHECK(detect_dataset_kind(test::scratch_dir("io_detect_folder")) == DatasetKind::folder);
}

TEST_CASE("TUM layout written here") {
  const auto dir = make_tum("io_tum_seq", true);
  const Sequence seq = Sequence::open(DatasetKind::tum, dir);
  CHECK(seq.name() == "io_tum_seq");
  REQUIRE(seq.size() == 3);
  CHECK(seq.frames()[1].timestamp == doctest::Approx(100.1));
  REQUIRE(seq.camera());
  CHECK(seq.camera()->fx() == 50.0);
  CHECK(*seq.fps() == 10.0);
  CHECK(seq.ground_truth().size() == 3);
  const cv::Mat gray = seq.load_gray(2);
  CHECK(gray.type() == CV_8UC1);
  CHECK(gray.cols == 64);
  CHECK_THROWS_AS((void)seq.load_gray(3), Error);

  // The config overrides the folder's camera; a wrong image size is then an error naming the image.
  write_text(dir / "other.yaml", std::string(camera_64x48).replace(std::string(camera_64x48).find("64"), 2, "80"));
  const Sequence other = Sequence::open(DatasetKind::tum, dir, dir / "other.yaml");
  CHECK(other.camera()->width() == 80);
  const Error size = error_of([&] { (void)other.load_gray(0); });
  CHECK(size.message().find("64x48 but the camera expects 80x48") != std::string::npos);
  CHECK(size.file() == other.frames()[0].image.string());

  // No camera.yaml, no config: no camera, and images are not size-checked.
  const Sequence bare = Sequence::open(DatasetKind::tum, make_tum("io_tum_bare", false));
  CHECK_FALSE(bare.camera());
  CHECK(bare.fps());
  CHECK(*bare.fps() == doctest::Approx(10.0));
  CHECK(bare.load_gray(0).rows == 48);
}

TEST_CASE("TUM layout errors") {
  const auto dir = make_tum("io_tum_bad", true);
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::tum, dir / "nope"); }).kind() == ErrorKind::io);
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::tum, test::scratch_dir("io_tum_empty")); }).file().find("rgb.txt") != std::string::npos);

  write_text(dir / "rgb.txt", "100.0 rgb/100.000000.png\n100.0 rgb/100.100000.png\n");
  Error e = error_of([&] { (void)Sequence::open(DatasetKind::tum, dir); });
  CHECK(e.line() == 2);
  CHECK(e.message().find("not greater") != std::string::npos);

  write_text(dir / "rgb.txt", "100.0 rgb/missing.png\n");
  e = error_of([&] { (void)Sequence::open(DatasetKind::tum, dir); });
  CHECK(e.line() == 1);
  CHECK(e.message().find("not found") != std::string::npos);

  write_text(dir / "rgb.txt", "100.0\n");
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::tum, dir); }).message().find("timestamp filename") != std::string::npos);
  write_text(dir / "rgb.txt", "# only a comment\n");
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::tum, dir); }).message().find("lists no images") != std::string::npos);

  write_text(dir / "rgb.txt", "100.0 rgb/100.000000.png\n");
  write_text(dir / "groundtruth.txt", "1 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n");
  e = error_of([&] { (void)Sequence::open(DatasetKind::tum, dir); });
  CHECK(e.file() == (dir / "groundtruth.txt").string());
  CHECK(e.line() == 2);

  write_text(dir / "groundtruth.txt", "");
  write_text(dir / "camera.yaml", "%YAML:1.0\nCamera.fx: 50.0\n");
  e = error_of([&] { (void)Sequence::open(DatasetKind::tum, dir); });
  CHECK(e.file() == (dir / "camera.yaml").string());
  CHECK(e.message().find("'Camera.fy': missing") != std::string::npos);
}

TEST_CASE("Images: corrupt, 16-bit and 4-channel files") {
  const auto dir = test::scratch_dir("io_images");
  write_text(dir / "empty.png", "");
  CHECK(error_of([&] { (void)load_gray_image(dir / "empty.png"); }).kind() == ErrorKind::corrupt_data);
  write_text(dir / "corrupt.png", "not a png at all");
  CHECK(error_of([&] { (void)load_gray_image(dir / "corrupt.png"); }).kind() == ErrorKind::corrupt_data);
  // A truncated real image.
  write_image(dir / "whole.png", 64, 48, 1);
  std::string bytes;
  {
    std::ifstream in(dir / "whole.png", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  write_text(dir / "truncated.png", bytes.substr(0, bytes.size() / 3));
  CHECK_THROWS_AS((void)load_gray_image(dir / "truncated.png"), Error);
  write_image(dir / "deep.png", 64, 48, 1, CV_16UC1);
  const Error deep = error_of([&] { (void)load_gray_image(dir / "deep.png"); });
  CHECK(deep.kind() == ErrorKind::unsupported);
  CHECK(deep.message().find("8-bit") != std::string::npos);
  write_image(dir / "rgba.png", 64, 48, 1, CV_8UC4);
  CHECK(load_gray_image(dir / "rgba.png").type() == CV_8UC1);
  write_image(dir / "color.jpg", 64, 48, 1, CV_8UC3);
  const cv::Mat gray = load_gray_image(dir / "color.jpg", cv::Size(64, 48));
  CHECK(gray.type() == CV_8UC1);
  CHECK_THROWS_WITH_AS((void)load_gray_image(dir / "color.jpg", cv::Size(48, 64)),
                       doctest::Contains("image is 64x48 but the camera expects 48x64"), Error);
  CHECK(error_of([&] { (void)load_gray_image(dir / "absent.png"); }).kind() == ErrorKind::io);
}

TEST_CASE("Image folder") {
  const auto dir = test::scratch_dir("io_folder");
  for (int i : {2, 0, 1, 10}) {
    // Appended, not `"f" + std::to_string(...)`: gcc 12 warns falsely (-Wrestrict) on that form.
    std::string name = "f";
    name += std::to_string(100 + i);
    name += ".png";
    write_image(dir / name, 64, 48, i);
  }
  write_text(dir / "notes.txt", "not an image\n");
  write_text(dir / "camera.yaml", camera_64x48);
  const Sequence seq = Sequence::open(DatasetKind::folder, dir, std::nullopt, 20.0);
  REQUIRE(seq.size() == 4);
  CHECK(seq.frames()[0].image.filename() == "f100.png");
  CHECK(seq.frames()[3].image.filename() == "f110.png");
  CHECK(seq.frames()[3].timestamp == doctest::Approx(0.15));
  CHECK(*seq.fps() == 20.0);
  CHECK(seq.camera()->width() == 64);
  CHECK(seq.ground_truth().empty());
  CHECK_THROWS_AS((void)Sequence::open(DatasetKind::folder, dir, std::nullopt, 0.0), Error);
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::folder, test::scratch_dir("io_folder_empty")); })
            .message().find("no image") != std::string::npos);
}

TEST_CASE("KITTI layout written here") {
  const auto root = test::scratch_dir("io_kitti");
  const auto seq_dir = root / "dataset" / "sequences" / "05";
  for (int i = 0; i < 3; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    write_image(seq_dir / "image_0" / name, 60, 20, i);
  }
  write_text(seq_dir / "times.txt", "0.0\n0.1\n0.2\n");
  write_text(seq_dir / "calib.txt", "P0: 700 0 30 0 0 710 10 0 0 0 1 0\nP1: 700 0 30 -380 0 710 10 0 0 0 1 0\n");
  write_text(root / "dataset" / "poses" / "05.txt",
             "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 1\n1 0 0 0 0 1 0 0 0 0 1 2\n");
  for (const auto& given : {root, root / "dataset", seq_dir}) {
    CAPTURE(given);
    const Sequence seq = Sequence::open(DatasetKind::kitti, given);
    CHECK(seq.name() == "05");
    REQUIRE(seq.size() == 3);
    CHECK(seq.camera()->fx() == 700.0);
    CHECK(seq.camera()->fy() == 710.0);
    CHECK(seq.camera()->width() == 60);
    CHECK(seq.camera()->height() == 20);
    REQUIRE(seq.ground_truth().size() == 3);
    CHECK(seq.ground_truth()[2].timestamp == 0.2);
    CHECK(seq.ground_truth()[2].pose.translation().z() == 2.0);
  }
  write_text(seq_dir / "times.txt", "0.0\n0.1\n");
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::kitti, seq_dir); }).message().find("holds 3 images") != std::string::npos);
  write_text(seq_dir / "times.txt", "0.0\n0.1\n0.3\n");
  write_text(seq_dir / "calib.txt", "P1: 1 2 3\n");
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::kitti, seq_dir); }).message().find("no P0 line") != std::string::npos);
  write_text(seq_dir / "calib.txt", "P0: 700 0 30 0 0 710 10\n");
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::kitti, seq_dir); }).message().find("needs 12 numbers") != std::string::npos);
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::kitti, root / "dataset" / "poses"); }).kind() == ErrorKind::io);
}

TEST_CASE("EuRoC layout written here") {
  const auto root = test::scratch_dir("io_euroc");
  const auto cam0 = root / "mav0" / "cam0";
  write_text(cam0 / "data.csv", "#timestamp [ns],filename\n1000000000,a.png\n1050000000,b.png\n");
  write_image(cam0 / "data" / "a.png", 40, 30, 0);
  write_image(cam0 / "data" / "b.png", 40, 30, 1);
  // T_BS: a 90° turn about z and an offset; the camera pose must be T_WB·T_BS.
  write_text(cam0 / "sensor.yaml",
             "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [0, -1, 0, 0.1,\n"
             "         1, 0, 0, 0.2,\n         0, 0, 1, 0.3,\n         0, 0, 0, 1]\nrate_hz: 20\nresolution: [40, 30]\n"
             "camera_model: pinhole\nintrinsics: [45.0, 46.0, 19.5, 14.5]\n"
             "distortion_model: radial-tangential\ndistortion_coefficients: [-0.28, 0.07, 0.0002, 0.00002]\n");
  write_text(root / "mav0" / "state_groundtruth_estimate0" / "data.csv",
             "#timestamp,px,py,pz,qw,qx,qy,qz\n1000000000,1,2,3,1,0,0,0\n1005000000,1,2,3,1,0,0,0\n");
  for (const auto& given : {root, root / "mav0"}) {
    const Sequence seq = Sequence::open(DatasetKind::euroc, given);
    CHECK(seq.name() == "io_euroc");
    REQUIRE(seq.size() == 2);
    CHECK(seq.frames()[1].timestamp == doctest::Approx(1.05));
    REQUIRE(seq.camera());
    CHECK(seq.camera()->fy() == 46.0);
    CHECK(seq.camera()->distortion().k1 == -0.28);
    CHECK(*seq.fps() == 20.0);
    REQUIRE(seq.ground_truth().size() == 2);
    const SE3& x = seq.ground_truth()[0].pose;
    CHECK((x.translation() - Vector3(1.1, 2.2, 3.3)).norm() < 1e-12);
    CHECK((x.rotation_matrix() * Vector3::UnitX() - Vector3::UnitY()).norm() < 1e-12);
  }
  write_text(cam0 / "data.csv", "#timestamp [ns],filename\n1000000000,a.png\n1000000000,b.png\n");
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::euroc, root); }).line() == 3);
  write_text(cam0 / "data.csv", "#timestamp [ns],filename\n1000000000,a.png\n");
  write_text(cam0 / "sensor.yaml", "%YAML:1.0\nresolution: [40, 30]\nintrinsics: [45.0, 46.0, 19.5]\n");
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::euroc, root); }).message().find("'intrinsics'") != std::string::npos);
  CHECK(error_of([&] { (void)Sequence::open(DatasetKind::euroc, root / "mav0" / "cam0" / "data"); }).kind() == ErrorKind::io);
}

TEST_CASE("Shared data: the four layouts") {
  if (auto p = test::shared_data("sequences/tum_fr3_cabinet_sub58")) {
    const Sequence seq = Sequence::open(DatasetKind::tum, *p);
    CHECK(seq.size() == 58);
    CHECK(seq.ground_truth().size() == 58);
    CHECK_FALSE(seq.camera());  // this copy ships no camera.yaml: give --config tum_fr3.yaml
    const cv::Mat img = seq.load_gray(0);
    CHECK(img.size() == cv::Size(640, 480));
    CHECK(img.type() == CV_8UC1);
  }
  if (auto p = test::shared_data("sequences/rendered_room_loop")) {
    const Sequence seq = Sequence::open(detect_dataset_kind(*p), *p);
    CHECK(seq.kind() == DatasetKind::tum);
    CHECK(seq.size() == 220);
    CHECK(seq.camera()->fx() == 500.0);
    CHECK(*seq.fps() == 10.0);
    CHECK(seq.load_gray(219).cols == 640);
  }
  if (auto p = test::shared_data("sequences/kitti_07_first160")) {
    const Sequence seq = Sequence::open(DatasetKind::kitti, *p);
    CHECK(seq.name() == "07");
    CHECK(seq.size() == 160);
    CHECK(seq.camera()->fx() == doctest::Approx(707.0912));
    CHECK(seq.camera()->cx() == doctest::Approx(601.8873));
    CHECK(seq.camera()->width() == 1226);
    CHECK(seq.camera()->height() == 370);
    CHECK(seq.ground_truth().size() == 160);
    CHECK(*seq.fps() == doctest::Approx(9.6).epsilon(0.05));
    CHECK(seq.load_gray(159).size() == cv::Size(1226, 370));
  }
  if (auto p = test::shared_data("sequences/euroc_v101_first20")) {
    const Sequence seq = Sequence::open(DatasetKind::euroc, *p);
    CHECK(seq.size() == 20);
    CHECK(seq.camera()->fx() == doctest::Approx(458.654));
    CHECK(seq.camera()->distortion().k1 == doctest::Approx(-0.28340811));
    CHECK(seq.camera()->width() == 752);
    CHECK(seq.ground_truth().size() >= 20);
    CHECK(seq.load_gray(0).size() == cv::Size(752, 480));
    // Camera and body differ by T_BS (about 6.5 cm apart).
    const auto body = read_euroc_trajectory(*p / "mav0/state_groundtruth_estimate0/data.csv");
    const double offset = (body[0].pose.translation() - seq.ground_truth()[0].pose.translation()).norm();
    CHECK(offset == doctest::Approx(0.0694).epsilon(0.05));
  }
}

TEST_CASE("A Sequence built from frames checks their timestamps") {
  SequenceData data;
  data.frames = {{0.0, "a.png"}, {0.1, "b.png"}};
  CHECK(Sequence(DatasetKind::folder, data).size() == 2);
  data.frames.push_back({0.1, "c.png"});
  CHECK_THROWS_WITH_AS(Sequence(DatasetKind::folder, data), doctest::Contains("frame 2"), Error);
}

TEST_CASE("The bundled demo sequence opens with its camera") {
  const Sequence seq = Sequence::open(DatasetKind::tum, test::repo_data("tum_fr3_cabinet_sub58"));
  CHECK(seq.name() == "tum_fr3_cabinet_sub58");
  CHECK(seq.size() == 58);
  REQUIRE(seq.camera());
  CHECK(seq.camera()->fx() == 535.4);
  CHECK(seq.camera()->width() == 640);
  CHECK_FALSE(seq.camera()->has_distortion());
  CHECK(*seq.fps() == doctest::Approx(1.5).epsilon(0.05));
  CHECK(seq.ground_truth().size() == 58);
  CHECK(seq.load_gray(57).size() == cv::Size(640, 480));
}

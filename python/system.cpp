// System, Vocabulary, maps and the Relocalizer.
//
// GIL and threads: `process`, `finish`, `localize` and the map and vocabulary file I/O run
// without the GIL, so other Python threads go on meanwhile. The C++ System is called from one
// thread at a time (system/system.hpp); a System or Relocalizer here therefore serializes its
// calls on a mutex of its own, which a second Python thread calling into the same object waits
// for (with the GIL released, so the first can finish).
//
// Lifetimes: accessors return copies (statistics, options, camera, poses, the graph, a
// FrameResult), never references into a System that Python could keep past it. A Map is shared
// (std::shared_ptr) between Python and the Relocalizers that use it; the vocabulary likewise
// between Python and every System, Relocalizer and recognizer built on it.

#include <cmath>
#include <memory>
#include <mutex>

#include "bindings.hpp"
#include "subslam/place/bow_place_recognizer.hpp"
#include "subslam/place/default_vocabulary.hpp"
#include "subslam/place/vocabulary.hpp"
#include "subslam/system/map_file.hpp"
#include "subslam/system/relocalizer.hpp"
#include "subslam/system/system.hpp"

namespace subslam::python {

namespace {

using SlamSystem = System<DefaultPolicies>;
using VocabularyPtr = std::shared_ptr<const Vocabulary>;

VocabularyPtr vocabulary_or_default(VocabularyPtr vocabulary) {
  if (vocabulary) return vocabulary;
  py::gil_scoped_release nogil;
  return std::make_shared<const Vocabulary>(Vocabulary::load(default_vocabulary_path()));
}

struct PySystem {
  std::unique_ptr<SlamSystem> system;
  VocabularyPtr vocabulary;
  std::mutex mutex;

  // Under the object's mutex, taken without the GIL so that a thread already inside can finish.
  template <typename F>
  auto locked(F&& f) {
    std::unique_lock lock(mutex, std::defer_lock);
    {
      py::gil_scoped_release nogil;
      lock.lock();
    }
    return f(*system);
  }
  template <typename F>
  auto locked_nogil(F&& f) {
    py::gil_scoped_release nogil;
    std::lock_guard lock(mutex);
    return f(*system);
  }
};

std::vector<StampedPose> poses_of(const std::vector<StampedFramePose>& poses, bool active_only) {
  std::vector<StampedPose> out;
  out.reserve(poses.size());
  for (const StampedFramePose& p : poses)
    if (!active_only || p.active) out.push_back({p.timestamp, p.pose});
  return out;
}

py::dict pose_details(const std::vector<StampedFramePose>& poses) {
  const std::size_t n = poses.size();
  py::array_t<std::int64_t> frame(static_cast<py::ssize_t>(n)), submap(static_cast<py::ssize_t>(n));
  py::array_t<bool> is_keyframe(static_cast<py::ssize_t>(n)), active(static_cast<py::ssize_t>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<py::ssize_t>(i);
    frame.mutable_at(k) = static_cast<std::int64_t>(poses[i].frame);
    submap.mutable_at(k) = static_cast<std::int64_t>(poses[i].submap);
    is_keyframe.mutable_at(k) = poses[i].is_keyframe;
    active.mutable_at(k) = poses[i].active;
  }
  py::dict out;
  out["poses"] = tum_rows(poses_of(poses, false));
  out["frame"] = frame;
  out["submap"] = submap;
  out["is_keyframe"] = is_keyframe;
  out["active"] = active;
  return out;
}

py::dict statistics_dict(const SystemStatistics& s) {
  py::dict d;
#define SUBSLAM_PY_STAT(name) d[#name] = s.name;
  SUBSLAM_PY_STAT(frames) SUBSLAM_PY_STAT(invalid_frames) SUBSLAM_PY_STAT(keyframes)
  SUBSLAM_PY_STAT(submaps) SUBSLAM_PY_STAT(tracking_edges) SUBSLAM_PY_STAT(loops_tried)
  SUBSLAM_PY_STAT(loops_accepted) SUBSLAM_PY_STAT(promoted_frames) SUBSLAM_PY_STAT(submap_rescales)
  SUBSLAM_PY_STAT(scale_drift_corrections) SUBSLAM_PY_STAT(local_refinements)
  SUBSLAM_PY_STAT(final_refinements) SUBSLAM_PY_STAT(final_reposed_frames)
  SUBSLAM_PY_STAT(final_refinement_left_out) SUBSLAM_PY_STAT(final_projected_observations)
  SUBSLAM_PY_STAT(final_fused_observations)
  SUBSLAM_PY_STAT(recovered_frames) SUBSLAM_PY_STAT(map_tracked_frames)
  SUBSLAM_PY_STAT(culled_landmarks) SUBSLAM_PY_STAT(regular_optimizations)
  SUBSLAM_PY_STAT(free_time_optimizations) SUBSLAM_PY_STAT(frontend_seconds)
  SUBSLAM_PY_STAT(optimization_seconds)
#undef SUBSLAM_PY_STAT
  return d;
}

struct PyRelocalizer {
  std::unique_ptr<Relocalizer<DefaultPolicies>> relocalizer;
  std::shared_ptr<const Map> map;
  std::mutex mutex;
};

void bind_vocabulary(py::module_& m) {
  py::class_<Vocabulary, std::shared_ptr<Vocabulary>>(m, "Vocabulary", "A bag-of-words vocabulary (place/vocabulary.hpp).")
      .def_static(
          "load",
          [](const std::filesystem::path& path) {
            py::gil_scoped_release nogil;
            return std::make_shared<Vocabulary>(Vocabulary::load(path));
          },
          py::arg("path"), "Reads a vocabulary file; subslam.Error when missing or corrupt.")
      .def_static("default_path", &default_vocabulary_path,
                  "The vocabulary the project ships: $SUBSLAM_VOCABULARY first, then the data "
                  "folders of the source tree and the install prefix; subslam.Error listing "
                  "every place tried when none exists.")
      .def("save", [](const Vocabulary& v, const std::filesystem::path& path) {
             py::gil_scoped_release nogil;
             v.save(path);
           }, py::arg("path"))
      .def_property_readonly("checksum", &Vocabulary::checksum)
      .def_property_readonly("branching", &Vocabulary::branching)
      .def_property_readonly("depth", &Vocabulary::depth)
      .def_property_readonly("empty", &Vocabulary::empty);
}

void bind_frame_result(py::module_& m) {
  py::enum_<FrameStatus>(m, "FrameStatus")
      .value("tracked", FrameStatus::tracked)
      .value("keyframe", FrameStatus::keyframe)
      .value("relocalized", FrameStatus::relocalized)
      .value("new_submap", FrameStatus::new_submap)
      .value("first_frame", FrameStatus::first_frame)
      .value("invalid_input", FrameStatus::invalid_input);

  py::class_<FrameResult>(m, "FrameResult", "What System.process says about one frame.")
      .def_readonly("frame", &FrameResult::frame)
      .def_readonly("status", &FrameResult::status)
      .def_readonly("is_keyframe", &FrameResult::is_keyframe)
      .def_readonly("keyframe", &FrameResult::keyframe, "The new keyframe, or the reference keyframe.")
      .def_readonly("submap", &FrameResult::submap)
      .def_readonly("tracking_edge", &FrameResult::tracking_edge)
      .def_readonly("loops_tried", &FrameResult::loops_tried)
      .def_readonly("loops_accepted", &FrameResult::loops_accepted)
      .def_property_readonly(
          "edges", [](const FrameResult& r) { return (r.tracking_edge ? 1 : 0) + r.loops_accepted; },
          "Edges the frame added to the graph: its tracking edge and accepted loops.")
      .def_readonly("inliers", &FrameResult::inliers)
      .def_readonly("pose", &FrameResult::pose, "Camera-to-world estimate at the time of processing.")
      .def("__repr__", [](const FrameResult& r) {
        return "FrameResult(frame=" + std::to_string(r.frame) + ", status=" + std::string(to_string(r.status)) +
               ", submap=" + std::to_string(r.submap) + ", edges=" +
               std::to_string((r.tracking_edge ? 1 : 0) + r.loops_accepted) + ", inliers=" +
               std::to_string(r.inliers) + ")";
      });
}

void bind_map(py::module_& m) {
  py::class_<Map, std::shared_ptr<Map>>(m, "Map",
                                       "A saved or exported map: keyframes, graph, trajectory "
                                       "(system/map.hpp). Shared with the Relocalizers built on it.")
      .def_property_readonly("camera", [](const Map& map) { return map.camera; })
      .def_property_readonly("options", [](const Map& map) { return map.options; })
      .def_property_readonly("vocabulary_checksum", [](const Map& map) { return map.vocabulary_checksum; })
      .def_property_readonly("graph", [](const Map& map) { return map.graph; }, "A copy of the pose graph.")
      .def("__len__", &Map::size)
      .def("keyframe_poses", [](const Map& map) {
        std::vector<StampedPose> out;
        for (const Keyframe& kf : map.keyframes) out.push_back({kf.timestamp, map.graph.vertex(kf.vertex).pose});
        return tum_rows(out);
      }, "N×8 [t, tx, ty, tz, qx, qy, qz, qw] of every keyframe.");

  m.def(
      "save_map",
      [](const std::filesystem::path& path, const Map& map) {
        py::gil_scoped_release nogil;
        save_map(path, map);
      },
      py::arg("path"), py::arg("map"), "Writes the map file atomically.");
  m.def(
      "load_map",
      [](const std::filesystem::path& path, std::shared_ptr<const Vocabulary> vocabulary) {
        py::gil_scoped_release nogil;
        return std::make_shared<Map>(vocabulary ? load_map(path, *vocabulary) : load_map(path));
      },
      py::arg("path"), py::arg("vocabulary") = py::none(),
      "Reads a map file; with a vocabulary, subslam.Error (version_mismatch) unless it is the map's.");
}

void bind_slam_system(py::module_& m) {
  py::class_<SystemStatistics>(m, "SystemStatistics")
      .def_readonly("frames", &SystemStatistics::frames)
      .def_readonly("invalid_frames", &SystemStatistics::invalid_frames)
      .def_readonly("keyframes", &SystemStatistics::keyframes)
      .def_readonly("submaps", &SystemStatistics::submaps)
      .def_readonly("tracking_edges", &SystemStatistics::tracking_edges)
      .def_readonly("loops_tried", &SystemStatistics::loops_tried)
      .def_readonly("loops_accepted", &SystemStatistics::loops_accepted)
      .def_readonly("frontend_seconds", &SystemStatistics::frontend_seconds)
      .def_readonly("optimization_seconds", &SystemStatistics::optimization_seconds)
      .def("to_dict", &statistics_dict, "Every counter and time, by its C++ name.")
      .def("__repr__", [](const SystemStatistics& s) { return "SystemStatistics(" + py::repr(statistics_dict(s)).cast<std::string>() + ")"; });

  py::class_<PySystem>(m, "System",
                       "The SLAM system with the default policies (system/system.hpp). Calls "
                       "into one System are serialized; process() and finish() release the GIL.")
      .def(py::init([](const Camera& camera, const SystemOptions& options, VocabularyPtr vocabulary) {
             auto out = std::make_unique<PySystem>();
             out->vocabulary = vocabulary_or_default(std::move(vocabulary));
             out->system = std::make_unique<SlamSystem>(camera, options, BowPlaceRecognizer(out->vocabulary));
             return out;
           }),
           py::arg("camera"), py::arg("options") = SystemOptions{}, py::arg("vocabulary") = py::none(),
           "A new map for `camera`; the shipped vocabulary when `vocabulary` is None.")
      .def_static(
          "from_map",
          [](const Map& map, std::optional<SystemOptions> options, VocabularyPtr vocabulary) {
            auto out = std::make_unique<PySystem>();
            out->vocabulary = vocabulary_or_default(std::move(vocabulary));
            out->system = std::make_unique<SlamSystem>(map, options.value_or(map.options),
                                                       BowPlaceRecognizer(out->vocabulary));
            return out;
          },
          py::arg("map"), py::arg("options") = py::none(), py::arg("vocabulary") = py::none(),
          "Continues mapping from a map (with its options when `options` is None); later "
          "frames must have later timestamps.")
      .def(
          "process",
          [](PySystem& self, const py::array& image, double timestamp) {
            py::array keep;
            const cv::Mat view = image_view(image, keep, "System.process");
            const FrameResult result = self.locked_nogil([&](SlamSystem& s) { return s.process(view, timestamp); });
            if (result.status == FrameStatus::invalid_input)
              throw py::value_error("System.process: " + std::string(result.message) +
                                    " (frame refused; the System is unchanged)");
            return result;
          },
          py::arg("image"), py::arg("timestamp"),
          "Processes one frame: a uint8 numpy image, H×W gray or H×W×3 BGR, of the camera's "
          "size, read in place when C-contiguous; timestamps in seconds, strictly increasing. "
          "A refused frame (dtype, shape, size, non-finite or non-increasing timestamp) raises "
          "ValueError and leaves the System as it was.")
      .def("finish", [](PySystem& self) { self.locked_nogil([](SlamSystem& s) { s.finish(); }); },
           "Stops the worker, runs the final optimization and discards unconstrained keyframes.")
      .def_property_readonly("camera", [](PySystem& self) { return self.locked([](SlamSystem& s) { return s.camera(); }); })
      .def_property_readonly("options", [](PySystem& self) { return self.locked([](SlamSystem& s) { return s.options(); }); })
      .def_property_readonly("vocabulary", [](const PySystem& self) { return self.vocabulary; })
      .def_property_readonly("statistics", [](PySystem& self) { return self.locked([](SlamSystem& s) { return s.statistics(); }); })
      .def("merged_fraction", [](PySystem& self) { return self.locked([](SlamSystem& s) { return s.merged_fraction(); }); },
           "Share of the posed frames in the largest merged component.")
      .def("exploration_complete", [](PySystem& self) { return self.locked([](SlamSystem& s) { return s.exploration_complete(); }); })
      .def(
          "frame_poses",
          [](PySystem& self, bool active_only) {
            return tum_rows(poses_of(self.locked([](SlamSystem& s) { return s.frame_poses(); }), active_only));
          },
          py::arg("active_only") = false,
          "Every posed frame as N×8 [t, tx, ty, tz, qx, qy, qz, qw] (camera-to-world, the rows "
          "of a TUM file); `active_only` leaves out frames whose keyframe was discarded.")
      .def(
          "keyframe_poses",
          [](PySystem& self, bool active_only) {
            return tum_rows(poses_of(self.locked([](SlamSystem& s) { return s.keyframe_poses(); }), active_only));
          },
          py::arg("active_only") = false, "Every keyframe as N×8, as frame_poses.")
      .def("frame_pose_details", [](PySystem& self) { return pose_details(self.locked([](SlamSystem& s) { return s.frame_poses(); })); },
           "dict of arrays: poses (N×8), frame, submap, is_keyframe, active.")
      .def("keyframe_pose_details", [](PySystem& self) { return pose_details(self.locked([](SlamSystem& s) { return s.keyframe_poses(); })); })
      .def("keyframe_components", [](PySystem& self) { return self.locked([](SlamSystem& s) { return s.keyframe_components(); }); },
           "Merged component of every keyframe.")
      .def("graph", [](PySystem& self) { return self.locked([](SlamSystem& s) { return s.graph(); }); },
           "A copy of the pose graph.")
      .def("export_map", [](PySystem& self) { return std::make_shared<Map>(self.locked_nogil([](SlamSystem& s) { return s.export_map(); })); },
           "Everything needed to save the map, relocalize in it or continue mapping from it.");
}

void bind_relocalizer(py::module_& m) {
  py::class_<RelocalizerOptions>(m, "RelocalizerOptions")
      .def(py::init([](std::size_t candidates, int min_inliers, bool use_pnp, int solver_iterations, std::uint64_t seed) {
             RelocalizerOptions o{candidates, min_inliers, use_pnp, solver_iterations, seed};
             o.validate();
             return o;
           }),
           py::kw_only(), py::arg("candidates") = RelocalizerOptions{}.candidates,
           py::arg("min_inliers") = RelocalizerOptions{}.min_inliers, py::arg("use_pnp") = RelocalizerOptions{}.use_pnp,
           py::arg("solver_iterations") = RelocalizerOptions{}.solver_iterations, py::arg("seed") = RelocalizerOptions{}.seed)
      .def_readwrite("candidates", &RelocalizerOptions::candidates)
      .def_readwrite("min_inliers", &RelocalizerOptions::min_inliers)
      .def_readwrite("use_pnp", &RelocalizerOptions::use_pnp)
      .def_readwrite("solver_iterations", &RelocalizerOptions::solver_iterations)
      .def_readwrite("seed", &RelocalizerOptions::seed)
      .def("validate", &RelocalizerOptions::validate);

  py::enum_<RelocalizationSource>(m, "RelocalizationSource")
      .value("none", RelocalizationSource::none)
      .value("graph", RelocalizationSource::graph)
      .value("pnp", RelocalizationSource::pnp);

  py::class_<Relocalization>(m, "Relocalization", "The answer of Relocalizer.localize; true when localized.")
      .def_property_readonly("localized", &Relocalization::localized)
      .def("__bool__", &Relocalization::localized)
      .def_readonly("pose", &Relocalization::pose, "Camera-to-world, in the map's frame.")
      .def_readonly("source", &Relocalization::source)
      .def_readonly("candidates_tried", &Relocalization::candidates_tried)
      .def_readonly("pnp_inliers", &Relocalization::pnp_inliers)
      .def_readonly("support", &Relocalization::support)
      .def_readonly("submap", &Relocalization::submap)
      .def_property_readonly("keyframes", [](const Relocalization& r) {
        std::vector<KeyframeId> out;
        for (const RelocalizationEdge& e : r.edges) out.push_back(e.keyframe);
        return out;
      }, "Keyframes whose two-view check verified the image.");

  py::class_<PyRelocalizer>(m, "Relocalizer", "Localizes independent images in a map (system/relocalizer.hpp).")
      .def(py::init([](std::shared_ptr<Map> map, VocabularyPtr vocabulary, const RelocalizerOptions& options) {
             auto out = std::make_unique<PyRelocalizer>();
             out->map = map;
             vocabulary = vocabulary_or_default(std::move(vocabulary));
             py::gil_scoped_release nogil;
             out->relocalizer = std::make_unique<Relocalizer<DefaultPolicies>>(out->map, BowPlaceRecognizer(vocabulary), options);
             return out;
           }),
           py::arg("map"), py::arg("vocabulary") = py::none(), py::arg("options") = RelocalizerOptions{},
           "subslam.Error for an empty map or one built with another vocabulary.")
      .def_property_readonly("map", [](const PyRelocalizer& self) { return std::const_pointer_cast<Map>(self.map); })
      .def(
          "localize",
          [](PyRelocalizer& self, const py::array& image) {
            py::array keep;
            const cv::Mat view = image_view(image, keep, "Relocalizer.localize");
            py::gil_scoped_release nogil;
            std::lock_guard lock(self.mutex);
            return self.relocalizer->localize(view);
          },
          py::arg("image"),
          "The image's pose in the map, or a Relocalization that is false; subslam.Error for an "
          "image not of the map camera's size.");
}

}  // namespace

void bind_system(py::module_& m) {
  bind_vocabulary(m);
  bind_frame_result(m);
  bind_map(m);
  bind_slam_system(m);
  bind_relocalizer(m);
}

}  // namespace subslam::python

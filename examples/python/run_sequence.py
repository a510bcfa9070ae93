#!/usr/bin/env python3
"""subslam_run in Python: SLAM on a TUM, EuRoC, KITTI or folder sequence, or a video file (with
--config giving its Camera.* keys); prints the summary and the ATE when there is ground truth,
and writes the trajectory (TUM format) and a plot colored by submap."""
import argparse
import time

import subslam

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--dataset", required=True, choices=["tum", "euroc", "kitti", "folder", "video"])
parser.add_argument("path")
parser.add_argument("--config", help="YAML with Camera.* and System.* keys")
parser.add_argument("--output", help="trajectory file (TUM format)")
parser.add_argument("--plot", help="PNG of the trajectory, ground truth in gray")
parser.add_argument("--synchronous", action="store_true", help="no worker thread: reproducible output")
args = parser.parse_args()

options = subslam.SystemOptions.from_yaml(args.config) if args.config else subslam.SystemOptions()
options.synchronous = args.synchronous
if args.dataset == "video":
    if not args.config:
        parser.error("a video has no calibration: pass --config with Camera.* keys")
    camera, truth = subslam.Camera.from_yaml(args.config), None
    frames = subslam.VideoSource(args.path, size=(camera.width, camera.height))
else:
    frames = subslam.Sequence(args.dataset, args.path, args.config)
    camera, truth = frames.camera, frames.ground_truth
system = subslam.System(camera, options)
started = time.perf_counter()
for count, (timestamp, image) in enumerate(frames, 1):
    system.process(image, timestamp)
system.finish()
fps = count / (time.perf_counter() - started)
stats, details = system.statistics, system.frame_pose_details()
print(f"frames {count}, keyframes {stats.keyframes}, submaps {stats.submaps}, "
      f"merged {100 * system.merged_fraction():.1f}%, {fps:.2f} fps")
active = details["poses"][details["active"]]
report = subslam.evaluate_trajectory(active, truth) if truth is not None and len(truth) and len(active) >= 3 else None
if report:
    print(report.summary())
if args.output:
    subslam.write_tum_trajectory(args.output, details["poses"])
if args.plot:
    positions = report.ate.alignment.apply(active[:, 1:4]) if report else active[:, 1:4]
    subslam.plot_trajectories(args.plot, positions, ground_truth=truth[:, 1:4] if report else None,
                              submap=list(details["submap"][details["active"]]), title=args.path)

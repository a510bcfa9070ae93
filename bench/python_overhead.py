#!/usr/bin/env python3
"""What the Python layer costs per frame: System.process from Python against System::process in
C++ (py_reference_run time), both in synchronous mode on the same preloaded frames of the
shared rendered_room_loop, runs alternated. Prints one JSON line (docs/benchmarks.md, "Python").

  PYTHONPATH=build/python python3 bench/python_overhead.py --reference build/bin/py_reference_run [--repeat 5]

The shared data is looked for in $SUBSLAM_SHARED_DATA_DIR, else ../shared/data beside the
repository; without it the benchmark says so and exits 0, as the C++ benchmarks skip.
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

import subslam

SEQUENCE = "rendered_room_loop"


def python_run(sequence, frames, vocabulary):
    system = subslam.System(sequence.camera, subslam.SystemOptions(synchronous=True), vocabulary)
    seconds = 0.0
    for timestamp, image in frames:
        started = time.perf_counter()
        system.process(image, timestamp)
        seconds += time.perf_counter() - started
    return seconds, system.statistics.keyframes


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--reference", required=True, help="the py_reference_run program of the same build")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    root = pathlib.Path(__file__).resolve().parents[1]
    shared = pathlib.Path(os.environ.get("SUBSLAM_SHARED_DATA_DIR", root.parent / "shared" / "data"))
    path = shared / "sequences" / SEQUENCE
    if not path.is_dir():
        print(f"skipping {SEQUENCE}: {path} not found", file=sys.stderr)
        return
    sequence = subslam.Sequence("tum", path)
    frames = list(sequence)
    vocabulary = subslam.Vocabulary.load(subslam.Vocabulary.default_path())
    cpp, python = [], []
    for _ in range(args.repeat):
        line = subprocess.run([args.reference, "time", "tum", str(path)], check=True, capture_output=True,
                              text=True).stdout.strip().splitlines()[-1]
        reference = json.loads(line)
        cpp.append(reference["process_seconds"] / reference["frames"])
        seconds, keyframes = python_run(sequence, frames, vocabulary)
        if keyframes != reference["keyframes"]:
            sys.exit(f"the Python run made {keyframes} keyframes, the C++ one {reference['keyframes']}: not the same work")
        python.append(seconds / len(frames))
    cpp_ms, python_ms = 1e3 * statistics.median(cpp), 1e3 * statistics.median(python)
    print(json.dumps({"bench": "python_overhead", "sequence": SEQUENCE, "frames": len(frames), "repeat": args.repeat,
                      "cpp_ms_per_frame": round(cpp_ms, 4), "python_ms_per_frame": round(python_ms, 4),
                      "overhead_percent": round(100 * (python_ms / cpp_ms - 1), 2),
                      "cpp_ms_min": round(1e3 * min(cpp), 4), "python_ms_min": round(1e3 * min(python), 4),
                      "min_overhead_percent": round(100 * (min(python) / min(cpp) - 1), 2)}))


if __name__ == "__main__":
    main()

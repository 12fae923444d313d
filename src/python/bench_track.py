#!/usr/bin/env python3
"""Per-frame cost of tracking through the Python module, against the library's own timing of the same calls.

    PYTHONPATH=build/release/python python3 src/python/bench_track.py --model M.gfm --tracker T.gmbf VIDEO

Decodes VIDEO once, then tracks it --passes times, each pass with a fresh tracker. For the frames tracked from
the previous frame (not the detector's), it prints the wall and CPU time of each tracker.track() call as Python
sees it, and the library's own figure for the same frames (FaceTracker.summary(): the time inside FaceTracker::
Track, what `gombf track` reports as `regression` in summary.json); the difference is the binding's cost
(argument checks, building the result, the GIL hand-over). Compare with `gombf track VIDEO --model M.gfm
--tracker T.gmbf --out DIR`: parts.regression in DIR/summary.json.
"""

import argparse
import statistics
import time

import gombf


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("video")
    parser.add_argument("--model", required=True)
    parser.add_argument("--tracker", required=True)
    parser.add_argument("--passes", type=int, default=3)
    args = parser.parse_args()

    frames = list(gombf.FrameSource(args.video))
    model = gombf.FaceModel(args.model)
    wall, cpu, library_wall, library_cpu = [], [], [], []
    for _ in range(args.passes):
        tracker = gombf.FaceTracker(model, args.tracker)
        pass_wall, pass_cpu = 0.0, 0.0
        for image, timestamp_ms in frames:
            start_wall, start_cpu = time.perf_counter(), time.thread_time()
            result = tracker.track(image, timestamp_ms)
            call_wall, call_cpu = time.perf_counter() - start_wall, time.thread_time() - start_cpu
            if result.source == "tracked":
                wall.append(call_wall * 1000)
                cpu.append(call_cpu * 1000)
        summary = tracker.summary()
        library_wall.append(summary["regression_ms_per_frame"])
        library_cpu.append(summary["regression_cpu_ms_per_frame"])
    if not wall:
        raise SystemExit(f"no frame of {args.video} was tracked")
    python_wall, python_cpu = statistics.mean(wall), statistics.mean(cpu)
    inner_wall, inner_cpu = statistics.mean(library_wall), statistics.mean(library_cpu)
    print(f"{len(frames)} frames x {args.passes} passes, {len(wall)} tracked from the previous frame")
    print(f"tracker.track() in Python: wall mean {python_wall:.3f} ms (median {statistics.median(wall):.3f}), "
          f"CPU mean {python_cpu:.3f} ms (median {statistics.median(cpu):.3f})")
    print(f"inside the library (FaceTracker::Track): wall {inner_wall:.3f} ms, CPU {inner_cpu:.3f} ms per frame")
    print(f"binding overhead: wall {python_wall - inner_wall:+.3f} ms, CPU {python_cpu - inner_cpu:+.3f} ms per frame "
          f"({100 * (python_cpu - inner_cpu) / inner_cpu:+.1f}% of the CPU time)")


if __name__ == "__main__":
    main()

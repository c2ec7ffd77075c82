"""Classifier speed as missions use it: the scans and drifted pose estimates of a real ``live`` mission.

The shipped ``live`` mission (seed 1) runs in simulation for ``--seconds`` of mission time; every
(scan, estimated pose) pair its robots hand to FeatureClassifier.classify is recorded (the estimate drifts
as the simulator's localization does, so scan-to-map alignment takes its real number of rounds). The pairs
are then classified again by a fresh classifier per robot, each call timed in thread CPU time, together
with a region update (default RegionParams, nothing camera-seen). Prints median and p99 per call and the ray casts per
classify. Usage: python benchmarks/classifier_mission.py [--seconds 120]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from live_bt.executive.mission_run import prepare_run
from live_bt.maps import raycast
from live_bt.perception.feature_classifier import FeatureClassifier
from live_bt.perception.region_tracker import RegionTracker


def record(seconds: float) -> tuple[dict, dict]:
    """Per robot: the (scan, pose) pairs classified in ``seconds`` of the live mission, and its classifier."""
    run = prepare_run("live", seed=1, time_limit=seconds)
    calls: dict[str, list] = {}
    made: dict[str, FeatureClassifier] = {}
    for rt in run.runtimes:
        if rt.classifier is None:
            continue
        made[rt.name] = rt.classifier
        original = rt.classifier.classify

        def spy(scan, pose, name=rt.name, original=original):
            calls.setdefault(name, []).append((scan, pose))
            return original(scan, pose)

        rt.classifier.classify = spy
    run.run()
    run.close()
    return calls, made


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=120.0, help="mission time to record")
    args = ap.parse_args()
    calls, made = record(args.seconds)
    casts = [0]
    original_cast = raycast.RayCaster.cast

    def counted(self, *a, **k):
        casts[0] += 1
        return original_cast(self, *a, **k)

    classify_t, total_t, n = [], [], 0
    raycast.RayCaster.cast = counted
    try:
        for name, pairs in calls.items():
            used = made[name]
            classifier = FeatureClassifier(used.segments, used.params)
            regions = RegionTracker()
            for k, (scan, pose) in enumerate(pairs):
                c0 = time.thread_time()
                c = classifier.classify(scan, pose)
                c1 = time.thread_time()
                regions.update(c, lambda xy: np.zeros(len(xy), dtype=bool), float(scan.stamp))
                c2 = time.thread_time()
                if k >= 3:  # the first calls of each robot warm the kernels
                    classify_t.append(c1 - c0)
                    total_t.append(c2 - c0)
                n += 1
    finally:
        raycast.RayCaster.cast = original_cast
    print(f"live mission, seed 1, {args.seconds:.0f} s of mission time: {n} classify calls from "
          f"{len(calls)} robots (drifted estimates), {casts[0] / max(n, 1):.2f} ray casts per classify")
    print(f"classify: median {statistics.median(classify_t) * 1e3:.3f} ms, "
          f"p99 {np.percentile(classify_t, 99) * 1e3:.3f} ms (thread CPU time)")
    print(f"classify + region update: median {statistics.median(total_t) * 1e3:.3f} ms, "
          f"p99 {np.percentile(total_t, 99) * 1e3:.3f} ms")
    print(f"classify_mission_median: {statistics.median(classify_t) * 1e3:.3f} ms")


if __name__ == "__main__":
    main()

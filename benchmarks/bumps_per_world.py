"""HSR bumps per 100 m of HSR path, per world, from finished bench folders (``live-bt bench --out DIR``).

Reads every trial's result.json below each DIR given; a bump is a robot failure with reason ``bumped``.
Prints per world and setting: trials, HSR Navigation Failures, bumps, HSR metres, bumps per 100 m, and the times a
robot gave way to a teammate (GiveWay's 'giving way to' events in events.jsonl); the last line
is the largest ratio between worlds' bumps per 100 m (``inf`` when one world bumps and another never does).
With so few bumps the ratio of two rates is mostly noise: each world's rate gets its exact 95 % Poisson interval
(Garwood), and each pair an exact one-sided test of "more than twice the other's rate" (conditional on the pair's
bumps, the first world's count is binomial; Przyborowski & Wilenski 1940), printed as a p-value.
Usage: python benchmarks/bumps_per_world.py runs/bench_apartment runs/bench_joydeepb ...
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

from scipy import stats


def collect(folder: Path) -> dict[tuple[str, str], dict[str, float]]:
    out: dict[tuple[str, str], dict[str, float]] = defaultdict(lambda: defaultdict(float))
    for path in sorted(folder.glob("trials/*/*/result.json")):
        r = json.loads(path.read_text())
        cell = out[(r.get("world", "?"), r["setting"])]
        cell["trials"] += 1
        cell["nav_failures"] += r.get("failure_mode") == "HSR Navigation Failure"
        for rob in r["robots"].values():
            if rob.get("kind") != "a1":
                cell["metres"] += float(rob["path_length_true_m"])
        cell["bumps"] += sum(f["reason"] == "bumped" for f in r.get("robot_failures", []) if f.get("kind") != "a1")
        events = path.parent / "events.jsonl"
        if events.exists():
            cell["gave_way"] += sum(": giving way to " in json.loads(line).get("event", "")
                                    for line in events.read_text().splitlines() if line.strip())
    return out


def poisson_interval(count: float, level: float = 0.95) -> tuple[float, float]:
    """Exact (Garwood) interval of a Poisson mean from one ``count``."""
    a = (1 - level) / 2
    lo = 0.0 if count == 0 else stats.chi2.ppf(a, 2 * count) / 2
    return float(lo), float(stats.chi2.ppf(1 - a, 2 * count + 2) / 2)


def more_than_ratio_p(ba: float, ma: float, bb: float, mb: float, ratio: float) -> float:
    """One-sided p-value of "world a's rate is more than ``ratio`` times b's" against a at exactly ``ratio``
    times: given n = ba + bb bumps, ba is binomial(n, ratio ma / (ratio ma + mb)); small p: a is that much
    worse. 1.0 when neither bumped."""
    n = int(ba + bb)
    if n == 0:
        return 1.0
    return float(stats.binom.sf(int(ba) - 1, n, ratio * ma / (ratio * ma + mb)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    args = ap.parse_args()
    per_world: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0])
    print(f"{'world':<16} {'setting':<13} {'trials':>6} {'HSR nav fail':>12} {'bumps':>5} {'HSR m':>8} {'/100 m':>7} "
          f"{'gave way':>8}")
    for folder in args.folders:
        for (world, setting), c in sorted(collect(folder).items()):
            rate = 100 * c["bumps"] / c["metres"] if c["metres"] else float("nan")
            print(f"{world:<16} {setting:<13} {int(c['trials']):>6} {int(c['nav_failures']):>12} {int(c['bumps']):>5} "
                  f"{c['metres']:>8.0f} {rate:>7.2f} {int(c['gave_way']):>8}")
            per_world[world][0] += c["bumps"]
            per_world[world][1] += c["metres"]
    rates = {w: 100 * b / m for w, (b, m) in per_world.items() if m}
    if not rates:
        raise SystemExit(f"no finished trials under {', '.join(map(str, args.folders))}")
    for w, r in rates.items():
        lo95, hi95 = poisson_interval(per_world[w][0])
        m = per_world[w][1] / 100
        print(f"{w}: {r:.2f} bumps per 100 m of HSR path (95 % interval {lo95 / m:.3f}-{hi95 / m:.3f}; "
              f"{int(per_world[w][0])} bumps in {per_world[w][1]:.0f} m)")
    worse = []
    for a, b in [(a, b) for a in rates for b in rates if a != b]:
        (ba, ma), (bb, mb) = per_world[a], per_world[b]
        p = more_than_ratio_p(ba, ma, bb, mb, 2.0)
        print(f"{a} bumps more than 2x as often as {b}: p = {p:.3f} ({int(ba)} of the pair's {int(ba + bb)} bumps)")
        if p < 0.05:
            worse.append(f"{a} over {b}")
    print("worlds more than 2x apart at the 5 % level: " + (", ".join(worse) if worse else "none"))
    lo, hi = min(rates.values()), max(rates.values())
    ratio = hi / lo if lo > 0 else (1.0 if hi == 0 else float("inf"))
    print(f"bumps_per_100m_ratio_across_worlds: {ratio:.2f}")


if __name__ == "__main__":
    main()

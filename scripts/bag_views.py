"""Draw what RViz (docs/live_bt.rviz) and Foxglove (docs/foxglove_layout.json) show of a run bag, with matplotlib.

    python scripts/bag_views.py runs/latest/bag docs/ --at 120

Writes DIR/rviz_view.png (the top-down map view of the RViz config) and DIR/foxglove_view.png (the layout's
panels: map view, entropy plot, each robot's active tree node over time, detections) from the bag's own
messages at mission time ``--at`` (default: the end), read with the rosbags reader. A drawing of the same
data, not a screenshot of either program.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from rosbags.rosbag2 import Reader  # noqa: E402

from live_bt.results.bag_messages import typestore  # noqa: E402

COLORS = {"a1": "#ff3030", "hsr": "#30a0ff"}


def read(bag: Path) -> dict[str, list[tuple[float, object]]]:
    ts, topics = typestore(), {}
    with Reader(bag) as reader:
        for conn, stamp, raw in reader.messages():
            topics.setdefault(conn.topic, []).append((stamp * 1e-9, ts.deserialize_cdr(raw, conn.msgtype)))
    return topics


def last(msgs, at):
    before = [m for t, m in msgs if t <= at + 1e-9]
    return before[-1] if before else None


def yaw(q) -> float:
    return 2 * math.atan2(q.z, q.w)


def grid_image(ax, grid, cmap, alpha):
    info = grid.info
    data = np.asarray(grid.data, dtype=float).reshape(info.height, info.width)
    data[data < 0] = np.nan
    x0, y0 = info.origin.position.x, info.origin.position.y
    ax.imshow(data, origin="lower", cmap=cmap, alpha=alpha, vmin=0, vmax=100,
              extent=(x0, x0 + info.width * info.resolution, y0, y0 + info.height * info.resolution))


def map_view(ax, topics, at):
    ax.set_facecolor("#303030")
    grid_image(ax, topics["/map"][0][1], "Greys", 1.0)
    if (search := last(topics.get("/search_map", []), at)) is not None:
        grid_image(ax, search, "viridis", 0.35)
    robots = sorted({name.split("/")[1] for name in topics if name.endswith("/pose")})
    for r in robots:
        c = COLORS.get(r, "w")
        poses = [(t, m.pose) for t, m in topics[f"/{r}/pose"] if t <= at + 1e-9]
        xy = np.array([(p.position.x, p.position.y) for _, p in poses])
        ax.plot(xy[:, 0], xy[:, 1], color=c, lw=0.8, alpha=0.7)
        if (plan := last(topics.get(f"/{r}/global_plan", []), at)) is not None and plan.poses:
            pts = np.array([(p.pose.position.x, p.pose.position.y) for p in plan.poses])
            ax.plot(pts[:, 0], pts[:, 1], color="#00c800", lw=0.8, ls="--")
        for kind, fc in (("lidar", "#ffcc00"), ("camera", "#00ffff")):
            if (poly := last(topics.get(f"/{r}/{kind}_fov", []), at)) is not None:
                pts = np.array([(p.x, p.y) for p in poly.polygon.points])
                ax.fill(pts[:, 0], pts[:, 1], color=fc, alpha=0.25, lw=0)
        pose = poses[-1][1]
        px, py, th = pose.position.x, pose.position.y, yaw(pose.orientation)
        if (scan := last(topics.get(f"/{r}/scan", []), at)) is not None:
            rng = np.asarray(scan.ranges, dtype=float)
            ang = scan.angle_min + scan.angle_increment * np.arange(len(rng)) + th
            ok = np.isfinite(rng) & (rng < scan.range_max)
            ax.scatter(px + rng[ok] * np.cos(ang[ok]), py + rng[ok] * np.sin(ang[ok]), s=1.5, color=c)
        ax.arrow(px, py, 0.8 * math.cos(th), 0.8 * math.sin(th), width=0.12, color=c)
        ax.annotate(r, (px, py), color="k", fontsize=8, xytext=(6, 6), textcoords="offset points")
        for _, mk in topics.get(f"/{r}/priority_waypoint", []):
            p = mk.pose
            ax.arrow(p.position.x, p.position.y, 0.5 * math.cos(yaw(p.orientation)),
                     0.5 * math.sin(yaw(p.orientation)), width=0.06, color="#ff00ff")
    if (regions := last(topics.get("/inspection_regions", []), at)) is not None:
        for mk in regions.markers:
            if mk.action == 0:
                ax.scatter(mk.pose.position.x, mk.pose.position.y, s=25, color=(mk.color.r, mk.color.g, mk.color.b),
                           edgecolor="k", lw=0.4)
    labels = {}                                   # one label per target: its latest detection
    for t, arr in topics.get("/detections", []):
        if t <= at + 1e-9:
            for mk in arr.markers:
                if mk.type == 3:
                    ax.scatter(mk.pose.position.x, mk.pose.position.y, s=90, marker="s", color="#1a4dff",
                               edgecolor="w")
                elif mk.text:
                    labels[mk.ns] = (mk.text, mk.pose.position.x, mk.pose.position.y)
    for text, x, y in labels.values():
        ax.annotate(text, (x, y), color="k", fontsize=7, xytext=(6, -10), textcoords="offset points")
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(f"map frame, t = {at:.0f} s", fontsize=9)


def foxglove_view(topics, at, path):
    fig = plt.figure(figsize=(14, 7.5))
    gs = fig.add_gridspec(3, 2, width_ratios=(65, 35))
    map_view(fig.add_subplot(gs[:, 0]), topics, at)
    ax = fig.add_subplot(gs[0, 1])
    ent = [(t, m.data) for t, m in topics["/entropy"] if t <= at + 1e-9]
    ax.plot(*zip(*ent), color="#30a0ff")
    ax.set_title("Plot: /entropy.data", fontsize=9)
    ax = fig.add_subplot(gs[1, 1])
    robots = sorted({name.split("/")[1] for name in topics if name.endswith("/active_node")})
    names = sorted({m.data for r in robots for _, m in topics[f"/{r}/active_node"]})
    cmap = plt.get_cmap("tab20")
    for i, r in enumerate(robots):
        changes = [(t, m.data) for t, m in topics[f"/{r}/active_node"] if t <= at + 1e-9]
        for (t0, node), (t1, _) in zip(changes, changes[1:] + [(at, "")]):
            ax.barh(i, t1 - t0, left=t0, color=cmap(names.index(node) % 20), height=0.6)
    ax.set_yticks(range(len(robots)), [f"/{r}/active_node" for r in robots], fontsize=7)
    ax.legend(handles=[plt.Rectangle((0, 0), 1, 1, color=cmap(i % 20)) for i in range(len(names))], labels=names,
              fontsize=6, ncol=2, loc="upper left", bbox_to_anchor=(0, -0.15))
    ax.set_title("State Transitions: active tree node", fontsize=9)
    ax = fig.add_subplot(gs[2, 1])
    ax.axis("off")
    lines = [f"t = {t:6.1f} s  {mk.text}" for t, arr in topics.get("/detections", []) if t <= at + 1e-9
             for mk in arr.markers if mk.text]
    ax.text(0, 1, "Raw Messages: /detections\n" + "\n".join(lines[-12:]), va="top", family="monospace", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("bag", type=Path)
    p.add_argument("out_dir", type=Path)
    p.add_argument("--at", type=float, default=None, help="mission time to draw (s); default: the end")
    args = p.parse_args()
    topics = read(args.bag)
    at = max(t for t, _ in topics["/clock"]) if args.at is None else args.at
    fig, ax = plt.subplots(figsize=(10, 7.5))
    map_view(ax, topics, at)
    fig.tight_layout()
    fig.savefig(args.out_dir / "rviz_view.png", dpi=110)
    plt.close(fig)
    foxglove_view(topics, at, args.out_dir / "foxglove_view.png")
    print(f"wrote {args.out_dir / 'rviz_view.png'} and {args.out_dir / 'foxglove_view.png'} at t = {at:.1f} s")


if __name__ == "__main__":
    main()

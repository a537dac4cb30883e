#!/usr/bin/env python3
"""Draw a rollout trace (``hexcpg rollout --trace FILE.json``) as a PNG: obstacles shaded by
height, the desired path dashed, and the body's path with its start and end marked."""

import argparse
import json
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402


def box_corners(o):
    cx, cy = o["center"]
    hx, hy = o["half"]
    c, s = math.cos(o["yaw"]), math.sin(o["yaw"])
    return [(cx + c * x - s * y, cy + s * x + c * y) for x, y in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trace", help="JSON written by hexcpg rollout --trace")
    ap.add_argument("png", help="output PNG")
    args = ap.parse_args()
    with open(args.trace) as f:
        tr = json.load(f)
    traj = tr["trajectory"]
    xs = [p[1] for p in traj]
    ys = [p[2] for p in traj]
    pad = 1.0
    x0, x1 = min(xs + [0.0]) - pad, max(xs + [0.0]) + pad
    y0, y1 = min(ys + [0.0]) - pad, max(ys + [0.0]) + pad
    fig, ax = plt.subplots(figsize=(10, 10 * (y1 - y0) / max(x1 - x0, 1e-6) + 1.0))
    hmax = max([o["height"] for o in tr["obstacles"]] + [0.10])
    cmap = plt.get_cmap("Greys")
    for o in tr["obstacles"]:
        corners = box_corners(o)
        if all(x0 - 1 < x < x1 + 1 and y0 - 1 < y < y1 + 1 for x, y in corners):
            ax.add_patch(Polygon(corners, closed=True, color=cmap(0.3 + 0.6 * o["height"] / hmax), lw=0))
    path = tr["path"]
    ax.plot([p[0] for p in path], [p[1] for p in path], "--", color="tab:blue", lw=1.2, label="desired path")
    ax.plot(xs, ys, "-", color="tab:red", lw=2.0, label="body path")
    ax.plot(xs[0], ys[0], "o", color="tab:green", ms=8, label="start")
    ax.plot(xs[-1], ys[-1], "x" if tr["summary"]["fell"] else "s", color="black", ms=9, label="fell" if tr["summary"]["fell"] else "end")
    s = tr["summary"]
    ax.set_title(f"{s['terrain']} terrain, seed {s['seed']}: {s['distance_m']:.2f} m in {s['sim_seconds']:.0f} s, "
                 f"fitness {s['fitness']:.2f}, fell {s['fell']}")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()

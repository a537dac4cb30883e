"""Plots of `hexcpg evaluate --out DIR`: desired vs executed paths over the terrain, the paper's
Figures 7 (flat) and 8 (non-flat).

    .venv/bin/python scripts/plot_eval.py results/evaluation/results.json --out results/evaluation

One figure per terrain (figure7_flat.png, figure8_nonflat.png), one panel per path: the desired
path (dashed), the obstacles of run 0 shaded by height, and every run of every controller (run 0
drawn thicker; a cross marks a fall, a dot the goal reached).
"""
import argparse
import json
import math
import pathlib
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

COLORS = {"pgm": "tab:blue", "tripod": "tab:orange", "tuned-tripod": "tab:purple", "oracle": "tab:green"}
NAMES = {"flat": ("figure7_flat.png", "Flat terrain (cf. the paper's Fig. 7)"),
         "nonflat": ("figure8_nonflat.png", "Non-flat course, obstacle heights rising to 0.10 m (cf. Fig. 8)")}


def box(o):
    cx, cy, hx, hy, yaw, _ = o
    c, s = math.cos(yaw), math.sin(yaw)
    return [(cx + c * dx - s * dy, cy + s * dx + c * dy) for dx, dy in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", type=pathlib.Path)
    ap.add_argument("--out", type=pathlib.Path, required=True)
    a = ap.parse_args()
    data = json.loads(a.results.read_text())
    a.out.mkdir(parents=True, exist_ok=True)
    scenes = data["scenes"]
    for terrain in ["flat", "nonflat"]:
        sc = [s for s in scenes if s["terrain"] == terrain]
        if not sc:
            continue
        fig, axes = plt.subplots(1, len(sc), figsize=(6 * len(sc), 6), squeeze=False)
        for ax, s in zip(axes[0], sc):
            hmax = max([o[5] for o in s["obstacles"]] + [0.1])
            for o in s["obstacles"]:
                shade = 0.85 - 0.6 * o[5] / hmax
                ax.add_patch(Polygon(box(o), closed=True, color=(shade, shade, shade), lw=0))
            wp = s["waypoints"]
            ax.plot([p[0] for p in wp], [p[1] for p in wp], "k--", lw=1.5, label="desired path")
            for ep in data["episodes"]:
                if ep["terrain"] != terrain or ep["path"] != s["path"]:
                    continue
                tr = ep["trajectory"]
                col = COLORS.get(ep["controller"], "tab:red")
                lw, alpha = (1.8, 1.0) if ep["run"] == 0 else (0.8, 0.5)
                label = ep["controller"] if ep["run"] == 0 else None
                ax.plot([p[1] for p in tr], [p[2] for p in tr], color=col, lw=lw, alpha=alpha, label=label)
                end = tr[-1]
                if ep["fell"]:
                    ax.plot(end[1], end[2], "x", color=col, ms=8, mew=2)
                elif ep["success"]:
                    ax.plot(end[1], end[2], "o", color=col, ms=4)
            rows = [r for r in data["results"] if r["terrain"] == terrain and r["path"] == s["path"]]
            # One controller a line, so a single panel's title fits its width.
            summary = "\n".join(f"{r['controller']}: {r['mean_cross_track_m']:.2f} m, {r['successes']}/{r['runs']}"
                                 for r in rows)
            ax.set_title(f"path {s['path_name']}\n{summary}", fontsize=9)
            ax.set_aspect("equal")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            ax.grid(alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        name, title = NAMES[terrain]
        # Wrapped to the figure's width (about 9 characters an inch at this size).
        fig.suptitle(textwrap.fill(title + ": desired (dashed) vs executed paths; x = fall, dot = goal",
                                   width=int(9 * fig.get_figwidth())))
        fig.tight_layout()
        fig.savefig(a.out / name, dpi=110)
        plt.close(fig)
        print(f"wrote {a.out / name}")


if __name__ == "__main__":
    main()

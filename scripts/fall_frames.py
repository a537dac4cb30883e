"""Frames of a gait's fall on an obstacle field, as one contact sheet (issue 28, rung 1: is the
fall the gait or an artefact of the contact model?).

Runs ``hexcpg rollout`` with ``--video`` from the side and the chase camera, finds the fall in
its JSON, and tiles frames from before the fall to the fall (the side camera every frame of the
onset window, the chase camera every other) into one PNG. A fall that builds over several
frames with the feet in contact is the gait tipping; one that appears between two frames (a
body jumping, a foot sinking into a box) points at the contact model.

    .venv/bin/python scripts/fall_frames.py --out docs/data/fall_frames.png

Defaults: the high-step tripod (b 0.10 m, h 0.22 m, the tripod's phases and a0 0.08 m) on a
0.05 m box field (2 boxes per m^2) at curvature 0, 20 s, field seed 5, the window 7.0-7.6 s.
Needs the ``[scripts]`` extra (moviepy decodes the videos) and ``target/release/hexcpg``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def high_step_tripod() -> list[float]:
    """The tripod's 18 CPG parameters with every a0 0.08 m, b 0.10 m and h 0.22 m."""
    from hexcpg import _core

    p = [float(x) for x in _core.gait_params("tripod")]
    p[0:6], p[6:12], p[17] = [0.08] * 6, [0.10] * 6, 0.22
    return p


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", default=None, help="a rollout --params JSON file (default: the high-step tripod)")
    ap.add_argument("--obstacle-height", type=float, default=0.05)
    ap.add_argument("--density", type=float, default=2.0)
    ap.add_argument("--curvature", type=float, default=0.0)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--start", type=float, default=7.0, help="first frame of the onset window (s)")
    ap.add_argument("--end", type=float, default=7.6, help="last frame of the onset window (s)")
    ap.add_argument("--fps", type=int, default=20)
    ap.add_argument("--hexcpg", default=str(ROOT / "target" / "release" / "hexcpg"))
    ap.add_argument("--out", default="results/fall_frames.png")
    args = ap.parse_args(argv)
    if not 0 <= args.start < args.end:
        ap.error(f"--start and --end must satisfy 0 <= start < end, got {args.start} and {args.end}")
    if not 1 <= args.fps <= 60:
        ap.error(f"--fps must be in [1, 60], got {args.fps}")
    from moviepy import VideoFileClip
    from PIL import Image, ImageDraw

    with tempfile.TemporaryDirectory() as tmp:
        params = args.params
        if params is None:
            params = str(Path(tmp) / "params.json")
            Path(params).write_text(json.dumps({"cpg": high_step_tripod()}))
        common = [args.hexcpg, "rollout", "--params", params, "--terrain", "obstacles", "--obstacle-height",
                  str(args.obstacle_height), "--density", str(args.density), "--curvature", str(args.curvature),
                  "--seconds", str(args.seconds), "--seed", str(args.seed), "--fps", str(args.fps)]
        clips, summary = {}, None
        for cam in ("side", "chase"):
            video = Path(tmp) / f"{cam}.mp4"
            r = subprocess.run(common + ["--camera", cam, "--video", str(video), "--json"], capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"error: hexcpg rollout failed: {r.stderr.strip()}")
            summary = json.loads(r.stdout[r.stdout.index("{"):r.stdout.rindex("}") + 1])
            clips[cam] = VideoFileClip(str(video))
        end = min(args.end, summary["sim_seconds"])
        side_times = np.arange(args.start, end + 1e-9, 1.0 / args.fps)
        tiles = []
        for cam, times in (("side", side_times), ("chase", side_times[::2])):
            for t in times:
                im = Image.fromarray(clips[cam].get_frame(min(t, clips[cam].duration - 1e-3)))
                w, h = im.size
                im = im.crop((w // 8, h // 9, w - w // 8, h - h // 6))
                im = im.resize((im.width * 2 // 3, im.height * 2 // 3), Image.LANCZOS)
                ImageDraw.Draw(im).text((6, 6), f"{cam} t = {t:.2f} s", fill=(255, 255, 0))
                tiles.append(im)
        for c in clips.values():
            c.close()
    cols = 6
    w, h = tiles[0].size
    sheet = Image.new("RGB", (w * cols, h * ((len(tiles) + cols - 1) // cols)), "white")
    for k, im in enumerate(tiles):
        sheet.paste(im, ((k % cols) * w, (k // cols) * h))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(out, optimize=True)
    cause = summary.get("fall_cause")
    print(f"fell: {summary['fell']} ({cause}) at {summary['sim_seconds']:.2f} s; frames {args.start:.2f}-{end:.2f} s; "
          f"wrote {out}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Write rendered frames (PNG) of a HexCPG-v0 episode on the evaluation course: the tripod walks
evaluation path 1 for ``--steps`` control periods, then the frame of ``--camera`` is saved, and
with ``--views`` a strip of the three cameras (chase, side, top) at the same instant."""

import argparse
import pathlib

import gymnasium
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import hexcpg  # noqa: E402,F401  (registers HexCPG-v0)
from hexcpg import _core  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/frame.png")
    ap.add_argument("--views", default=None, help="also write the three cameras side by side here")
    ap.add_argument("--camera", default="chase", choices=_core.CAMERAS)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    env = gymnasium.make("HexCPG-v0", task="path", path=1, terrain="course", render_mode="rgb_array",
                         camera=args.camera, width=args.width, height=args.height)
    env.reset(seed=args.seed)
    a = env.unwrapped.params_to_action(_core.gait_params("tripod"))
    for _ in range(args.steps):
        *_, term, trunc, _ = env.step(a)
        if term or trunc:
            break
    pathlib.Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(args.out, env.render())
    print(f"wrote {args.out}")
    if args.views:
        ep = env.unwrapped._ep
        side = args.height
        strip = [_core.RendererHandle(side, side, cam).render(ep) for cam in _core.CAMERAS]
        plt.imsave(args.views, np.concatenate(strip, axis=1))
        print(f"wrote {args.views}")


if __name__ == "__main__":
    main()

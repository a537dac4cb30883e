#!/usr/bin/env python3
"""Write a rendered frame (PNG) of a HexCPG-v0 episode on the evaluation course: the tripod
walks evaluation path 1 for a few control periods, then the top-down picture is saved."""

import argparse

import gymnasium
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import hexcpg  # noqa: E402,F401  (registers HexCPG-v0)
from hexcpg import _core  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/frame.png")
    ap.add_argument("--steps", type=int, default=12)
    args = ap.parse_args()
    env = gymnasium.make("HexCPG-v0", task="path", path=1, terrain="course", render_mode="rgb_array")
    env.reset(seed=0)
    a = env.unwrapped.params_to_action(_core.gait_params("tripod"))
    for _ in range(args.steps):
        *_, term, trunc, _ = env.step(a)
        if term or trunc:
            break
    import pathlib

    pathlib.Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(args.out, env.render())
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

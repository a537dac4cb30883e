#!/usr/bin/env python3
"""The per-episode outcomes of a `hexcpg evaluate --out DIR` run, without the trajectories: a
compact file that two runs on the same episodes can be paired on (McNemar).

    python3 scripts/outcomes.py DIR/results.json OUT.json

OUT.json: {"episodes": [[controller, terrain, path, seed, run, episode_seed, success, fell,
timed_out, mean_cross_track_m], ...]}. Standard library only.
"""

import json
import sys


def main() -> int:
    src, out = sys.argv[1], sys.argv[2]
    with open(src) as f:
        r = json.load(f)
    rows = [[e["controller"], e["terrain"], e["path"], e["seed"], e["run"], e["episode_seed"], e["success"], e["fell"],
             e["timed_out"], e["mean_cross_track_m"]] for e in r["episodes"]]
    with open(out, "w") as f:
        json.dump({"source": src, "fields": ["controller", "terrain", "path", "seed", "run", "episode_seed", "success",
                                             "fell", "timed_out", "mean_cross_track_m"], "episodes": rows}, f)
    print(f"{len(rows)} episodes -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

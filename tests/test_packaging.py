"""The package declares what it imports: with only ``pip install .`` in an empty venv,
``gymnasium.make("HexCPG-v0", render_mode="rgb_array")``, ``check_env`` and ``render()`` work; and
the wheel ``maturin build --release`` makes installs alone, with no Rust on ``PATH``, and runs."""

from __future__ import annotations

import ast
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile


ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "hexcpg"
# Modules of the package that only an extra makes importable (named in their own docstrings).
OPTIONAL_MODULES = {"sb3.py": "sb3", "benchmarking.py": "sb3", "remote.py": "server"}


def _requirement_names(reqs: list[str]) -> set[str]:
    return {re.split(r"[\[<>=!~ ;]", r, maxsplit=1)[0].strip().lower().replace("_", "-") for r in reqs}


def _imports(path: pathlib.Path) -> set[str]:
    """Top-level names of every absolute import in a file (at any depth: lazy ones too)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


def test_every_third_party_import_of_the_package_is_declared():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = _requirement_names(project["dependencies"])
    extras = {k: _requirement_names(v) for k, v in project["optional-dependencies"].items()}
    # Import name -> distribution name where they differ.
    dist = {"stable_baselines3": "stable-baselines3", "yaml": "pyyaml", "grpc": "grpcio"}
    stdlib = set(sys.stdlib_module_names) | {"__future__", "hexcpg"}
    for f in sorted(PACKAGE.glob("*.py")):
        declared = core | extras.get(OPTIONAL_MODULES.get(f.name, ""), set())
        for mod in _imports(f) - stdlib:
            if mod == "torch" and "stable-baselines3" in declared:
                continue  # torch comes with stable-baselines3
            name = dist.get(mod, mod).lower().replace("_", "-")
            assert name in declared, f"python/hexcpg/{f.name} imports {mod!r}, which pyproject.toml does not declare"


CHECK = """
import warnings, gymnasium, hexcpg
from gymnasium.utils.env_checker import check_env
warnings.simplefilter("error")
env = gymnasium.make("HexCPG-v3", render_mode="rgb_array")
check_env(env.unwrapped)
warnings.filterwarnings("ignore", message=".*HexCPG-v0 is out of date.*")  # Gymnasium's note
check_env(gymnasium.make("HexCPG-v0").unwrapped)
env.reset(seed=0)
env.step(env.action_space.sample())
frame = env.render()
assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype.name == "uint8", frame.shape
print("ok", frame.shape)
"""


def test_plain_pip_install_into_an_empty_venv_gives_a_working_package(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "--quiet", str(ROOT)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]
    r = subprocess.run([str(py), "-W", "error", "-c", CHECK], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith("ok")


WHEEL_CHECK = CHECK.replace('print("ok", frame.shape)', """
import numpy as np
policy = hexcpg.PGMPolicy.default()
env = gymnasium.make("HexCPG-v0", task="path", path=1, terrain="flat")
obs, info = env.reset(seed=0)
steps, done = 0, False
while not done:
    action, _ = policy.predict(obs[None], episode_start=np.array([steps == 0]))
    obs, reward, terminated, truncated, info = env.step(action[0])
    steps, done = steps + 1, terminated or truncated
assert steps > 1 and not (info["fell"] and info["reached_goal"]), (steps, info)
print("ok", frame.shape, steps, info["reached_goal"])
""")


def test_the_wheel_installs_alone_and_runs_without_rust(tmp_path):
    """``maturin build --release`` (the venv's maturin) gives an abi3 wheel without debug info;
    a fresh venv with no cargo or rustc on ``PATH`` installs it and its dependencies alone, then
    runs ``check_env``, a rendered frame and one ``PGMPolicy`` episode."""
    maturin = pathlib.Path(sys.executable).with_name("maturin")
    out = tmp_path / "wheels"
    r = subprocess.run([str(maturin), "build", "--release", "--quiet", "--out", str(out)], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]
    (wheel,) = out.glob("hexcpg-*.whl")
    assert "abi3" in wheel.name, wheel.name
    with zipfile.ZipFile(wheel) as z:
        (so,) = [n for n in z.namelist() if n.startswith("hexcpg/_core") and n.endswith(".so")]
        ext = z.read(so)
    (tmp_path / "core.so").write_bytes(ext)
    sections = subprocess.run(["readelf", "-S", "-W", str(tmp_path / "core.so")], capture_output=True)
    assert sections.returncode == 0, sections.stderr
    assert b".debug_" not in sections.stdout, "the wheel's extension keeps debug info"
    print(f"wheel {wheel.name}: {wheel.stat().st_size / 1e6:.1f} MB")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    no_rust = [p for p in os.environ.get("PATH", "").split(os.pathsep)
               if p and not (pathlib.Path(p) / "cargo").exists() and not (pathlib.Path(p) / "rustc").exists()]
    env = dict(os.environ, PATH=os.pathsep.join([str(venv / "bin"), *no_rust]))
    env.pop("CARGO_HOME", None)
    assert shutil.which("cargo", path=env["PATH"]) is None
    py = venv / "bin" / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "--quiet", str(wheel)], capture_output=True, text=True,
                       env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    r = subprocess.run([str(py), "-W", "error", "-c", WHEEL_CHECK], capture_output=True, text=True, cwd=tmp_path,
                       env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith("ok"), r.stdout

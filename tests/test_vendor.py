"""The rapier fork kept honest: scripts/check_vendor.sh passes on the committed vendor/rapier3d and
fails when one byte of it changes."""

import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "check_vendor.sh"


def check(vendor: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", str(SCRIPT), str(vendor)], capture_output=True, text=True, timeout=300
    )


def test_the_committed_vendor_tree_is_the_crate_plus_the_patch():
    r = check(ROOT / "vendor" / "rapier3d")
    assert r.returncode == 0, r.stderr
    assert "rapier3d 0.36.1 + docs/rapier3d-0.36.1.patch" in r.stdout


def test_one_changed_byte_fails(tmp_path):
    copy = tmp_path / "rapier3d"
    shutil.copytree(ROOT / "vendor" / "rapier3d", copy, ignore=shutil.ignore_patterns("target"))
    f = copy / "src" / "lib.rs"
    data = bytearray(f.read_bytes())
    data[len(data) // 2] ^= 0x01
    f.write_bytes(bytes(data))
    r = check(copy)
    assert r.returncode == 1
    assert "lib.rs" in r.stdout and "is not crates.io's rapier3d 0.36.1" in r.stderr

"""The README's CLI synopsis is `hexcpg --help`'s, and docs/cli.md documents every flag."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))

import cli_synopsis  # noqa: E402


def test_the_readme_synopsis_is_generated_from_the_help():
    want = cli_synopsis.block()
    assert want in (ROOT / "README.md").read_text(), "run python scripts/cli_synopsis.py"
    # Every subcommand of `hexcpg --help` is there, with every one of its flags.
    for c in cli_synopsis.commands():
        assert f"hexcpg {c} " in want or want.count(f"hexcpg {c}\n")
        for flag, _, _ in cli_synopsis.flags(c):
            assert flag in want, (c, flag)


def test_docs_cli_md_documents_every_flag():
    assert cli_synopsis.missing_in_cli_md() == []


def test_the_readme_stays_under_15000_bytes():
    size = len((ROOT / "README.md").read_bytes())
    assert size < 15_000, f"README.md is {size} bytes: move detail into docs/"

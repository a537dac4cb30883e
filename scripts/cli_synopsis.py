#!/usr/bin/env python3
"""The README's CLI synopsis, generated from `hexcpg --help` and every `hexcpg <command> --help`.

    python scripts/cli_synopsis.py            # rewrite README.md's block (between the cli markers)
    python scripts/cli_synopsis.py --check    # exit 1 if the block is stale, or docs/cli.md lacks a flag

One line group per subcommand: its required flags (a value's name shortened to its initial:
`--out O`), then the names of its optional flags in one bracket, wrapped at 100 columns;
docs/cli.md has each flag's meaning, range and default. Standard library only; needs the built program.
"""

from __future__ import annotations

import argparse
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
HEXCPG = ROOT / "target" / "release" / "hexcpg"
README = ROOT / "README.md"
CLI_MD = ROOT / "docs" / "cli.md"
BEGIN, END = "<!-- cli:begin -->", "<!-- cli:end -->"
WIDTH = 100


def helptext(*args: str) -> str:
    return subprocess.run([str(HEXCPG), *args, "--help"], capture_output=True, text=True, check=True).stdout


def commands() -> list[str]:
    text = helptext()
    block = text.split("Commands:", 1)[1].split("\n\n", 1)[0]
    names = [ln.split()[0] for ln in block.splitlines() if ln.startswith("  ") and ln.split()]
    return [n for n in names if n != "help"]


def flags(command: str) -> list[tuple[str, str | None, bool]]:
    """(flag, value name or None, required) of a subcommand, in its help's order."""
    text = helptext(command)
    usage = text.split("Usage:", 1)[1].split("\n", 1)[0]
    out = []
    for ln in text.split("Options:", 1)[1].splitlines():
        m = re.match(r"\s+(?:-\w, )?(--[\w-]+)(?: <([\w-]+)>)?", ln)
        if not m or m.group(1) in ("--help", "--version"):
            continue
        flag, value = m.group(1), m.group(2)
        out.append((flag, value, re.search(rf"(?<!\[){re.escape(flag)}\b", usage) is not None))
    return out


def synopsis() -> str:
    lines = []
    for c in commands():
        head = f"hexcpg {c}"
        fl = flags(c)
        # The required flags with their value's initial, then the optional flags' names in one
        # bracket (docs/cli.md has their values, ranges and defaults).
        parts = [f"{flag} {value[0]}" if value else flag for flag, value, req in fl if req]
        optional = [flag for flag, _, req in fl if not req]
        if optional:
            optional[0], optional[-1] = "[" + optional[0], optional[-1] + "]"
        parts += optional
        line, indent = head, " " * (len(head) + 1)
        for p in parts:
            if len(line) + 1 + len(p) > WIDTH:
                lines.append(line)
                line = indent + p
            else:
                line += " " + p
        lines.append(line)
    return "\n".join(lines)


def block() -> str:
    return f"{BEGIN}\n```text\n{synopsis()}\n```\n{END}"


def missing_in_cli_md() -> list[str]:
    doc = CLI_MD.read_text()
    return [f"hexcpg {c} {f}" for c in commands() for f, _, _ in flags(c)
            if not re.search(rf"{re.escape(f)}(?![\w-])", doc)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if README.md's block is stale or docs/cli.md lacks a flag")
    args = ap.parse_args(argv)
    readme = README.read_text()
    if BEGIN not in readme or END not in readme:
        print(f"README.md has no {BEGIN} ... {END} block", file=sys.stderr)
        return 1
    head, rest = readme.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    want = head + block() + tail
    if args.check:
        bad = 0
        if want != readme:
            print("README.md's CLI synopsis is stale: run python scripts/cli_synopsis.py", file=sys.stderr)
            bad = 1
        for m in missing_in_cli_md():
            print(f"docs/cli.md does not document {m}", file=sys.stderr)
            bad = 1
        return bad
    if want != readme:
        README.write_text(want)
        print("wrote README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())

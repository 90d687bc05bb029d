#!/usr/bin/env python3
"""The house rules that a compiler does not check, run by CI (.ci/run).

    scripts/check-house.py            # all checks
    scripts/check-house.py lengths    # source files and functions only
    scripts/check-house.py links      # the links of the Markdown docs only
    scripts/check-house.py msrv       # the declared minimum Rust version only

- lengths: no library source file (crates/*/src, src/) over MAX_FILE_LINES lines, and no
  function over MAX_FN_LINES lines (from its `fn` line to its closing brace), outside tests
  (`tests/` and `benches/` folders, `#[cfg(test)]` items). Long files hide several concepts,
  long functions several steps; both are where the next change gets lost.
- links: every relative link of README.md and docs/*.md names a file of the checkout, and
  every `#anchor` into a Markdown page names one of its headings, so that docs that move
  or rename a page are caught.
- msrv: the workspace's `rust-version` is at least every dependency's `rust-version`
  (read from `cargo metadata`), so that the version the README promises really builds.

Exit status 0 when every check holds, 1 with one line per breach otherwise.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

MAX_FILE_LINES = 800
MAX_FN_LINES = 120
ROOT = Path(__file__).resolve().parent.parent
SKIP_DIRS = {"tests", "benches", "target", "examples", "fuzz"}

FN_RE = re.compile(
    r'^\s*(pub(\([^)]*\))?\s+)?(const\s+|async\s+|unsafe\s+|extern\s+"[^"]*"\s+)*fn\s+(\w+)'
)


def code_of(line):
    """The line without string/char literals and without its `//` comment, so that
    braces inside them are not counted."""
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])'", "''", line)
    return line.split("//")[0]


def item_end(lines, start):
    """The index of the line closing the item that opens at `start` (by brace depth), and
    whether it has a body at all (a `fn` declaration ending in `;` has none)."""
    depth, opened = 0, False
    for j in range(start, len(lines)):
        s = code_of(lines[j])
        depth += s.count("{") - s.count("}")
        opened = opened or "{" in s
        if opened and depth <= 0:
            return j, True
        if not opened and s.rstrip().endswith(";"):
            return j, False
    return len(lines) - 1, opened


def source_files():
    roots = [ROOT / "src"] + sorted((ROOT / "crates").glob("*/src"))
    for root in roots:
        for d, dirs, files in os.walk(root):
            dirs[:] = sorted(x for x in dirs if x not in SKIP_DIRS)
            for f in sorted(files):
                if f.endswith(".rs"):
                    yield Path(d) / f


def check_lengths():
    breaches = []
    for path in source_files():
        rel = path.relative_to(ROOT)
        lines = path.read_text(encoding="utf-8", errors="replace").split("\n")
        if len(lines) > MAX_FILE_LINES:
            breaches.append(f"{rel}: {len(lines)} lines (at most {MAX_FILE_LINES})")
        i = 0
        while i < len(lines):
            if re.match(r"^\s*#\[cfg\(test\)\]", lines[i]):
                i = item_end(lines, i + 1)[0] + 1
                continue
            m = FN_RE.match(lines[i])
            if m:
                end, has_body = item_end(lines, i)
                n = end - i + 1
                if has_body and n > MAX_FN_LINES:
                    breaches.append(
                        f"{rel}:{i + 1}: fn {m.group(4)} is {n} lines (at most {MAX_FN_LINES})"
                    )
            i += 1
    return breaches


LINK_RE = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def anchors(path):
    """The anchors GitHub gives the headings of a Markdown page: lower case, punctuation
    other than `-` and `_` dropped, spaces as `-`."""
    out = set()
    in_code = False
    for line in path.read_text(encoding="utf-8").split("\n"):
        if line.startswith("```"):
            in_code = not in_code
        m = re.match(r"^#+\s+(.*)$", line)
        if m and not in_code:
            text = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower())
            out.add(text.replace(" ", "-"))
    return out


def check_links():
    breaches = []
    pages = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
    for page in pages:
        in_code = False
        for n, line in enumerate(page.read_text(encoding="utf-8").split("\n"), 1):
            if line.startswith("```"):
                in_code = not in_code
            if in_code:
                continue
            for target in LINK_RE.findall(line):
                if re.match(r"^[a-z]+:", target):
                    continue  # http:, https:, mailto:
                file_part, _, anchor = target.partition("#")
                dest = (page.parent / file_part).resolve() if file_part else page
                rel = page.relative_to(ROOT)
                if not dest.exists():
                    breaches.append(f"{rel}:{n}: link to {target}: no such file")
                elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                    breaches.append(f"{rel}:{n}: link to {target}: no such heading")
    return breaches


def version(text):
    """`1.85` and `1.85.0` are the same version."""
    parts = [int(x) for x in text.split(".")]
    return tuple(parts + [0] * (3 - len(parts)))


def check_msrv():
    meta = json.loads(
        subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--locked"],
            cwd=ROOT,
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    members = set(meta["workspace_members"])
    declared = {p["rust_version"] for p in meta["packages"] if p["id"] in members}
    if len(declared) != 1 or None in declared:
        return [f"workspace members declare rust-version {sorted(map(str, declared))}: one is expected"]
    msrv = declared.pop()
    breaches = []
    for p in meta["packages"]:
        rv = p.get("rust_version")
        if p["id"] not in members and rv and version(rv) > version(msrv):
            breaches.append(
                f"{p['name']} {p['version']} needs Rust {rv}, the workspace declares {msrv}"
            )
    return breaches


def main(argv):
    checks = {"lengths": check_lengths, "links": check_links, "msrv": check_msrv}
    names = argv[1:] or list(checks)
    unknown = [n for n in names if n not in checks]
    if unknown:
        print(f"unknown check {unknown[0]!r}; the checks: {', '.join(checks)}", file=sys.stderr)
        return 2
    failed = False
    for name in names:
        breaches = checks[name]()
        for b in breaches:
            print(f"{name}: {b}")
        failed = failed or bool(breaches)
        if not breaches:
            print(f"{name}: ok")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

#!/usr/bin/env python3
"""Checks that every relative link in the README, REPRODUCTION.md and docs/ resolves: the file
exists, and an anchor names a heading of its page (as the code host makes heading anchors).
Prints one line per broken link and exits 1 if there is any. CI runs it.

    python3 tools/check_links.py [FILE.md ...]
"""

import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def prose(path):
    """The lines of a Markdown file outside fenced code blocks, with their numbers, and the
    inline code spans blanked (a link inside backticks is not a link)."""
    fenced = False
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            if line.lstrip().startswith("```"):
                fenced = not fenced
                continue
            if not fenced:
                yield number, re.sub(r"`[^`]*`", "``", line)


def anchors(path):
    """The anchors of a Markdown file's headings: lower case, punctuation but hyphens and
    underscores dropped, spaces as hyphens; a repeated heading gets -1, -2, ..."""
    seen = {}
    for _, line in prose(path):
        m = re.match(r"^(#{1,6}) +(.*?) *#*$", line.rstrip("\n"))
        if not m:
            continue
        slug = re.sub(r"[^\w\- ]", "", m.group(2).replace("``", "").lower()).replace(" ", "-")
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        yield slug if count == 0 else f"{slug}-{count}"


def broken(path):
    """Each broken relative link of one file, as a message."""
    here = os.path.dirname(path)
    for number, line in prose(path):
        for target in LINK.findall(line):
            if re.match(r"^[a-z]+:", target):
                continue  # a web address or mailto: not checked offline
            file, _, anchor = target.partition("#")
            resolved = os.path.normpath(os.path.join(here, file)) if file else path
            where = f"{os.path.relpath(path, ROOT)}:{number}"
            if not os.path.exists(resolved):
                yield f"{where}: {target}: no such file"
            elif anchor and resolved.endswith(".md") and anchor not in set(anchors(resolved)):
                yield f"{where}: {target}: no heading with that anchor"


def main():
    files = sys.argv[1:] or (
        [os.path.join(ROOT, name) for name in ["README.md", "REPRODUCTION.md"]]
        + sorted(os.path.join(ROOT, "docs", f) for f in os.listdir(os.path.join(ROOT, "docs"))
                 if f.endswith(".md")))
    problems = [message for path in files for message in broken(os.path.abspath(path))]
    for message in problems:
        print(message)
    checked = len(files)
    print(f"{checked} files checked, {len(problems)} broken links", file=sys.stderr)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()

"""Generated tables live in REPRODUCTION.md between two marker lines, so a report script can
rewrite them in place (and only them) while the prose around them stays hand-written."""

import os
import sys


def write_between(path, begin, end, text):
    """Replaces what lies between the lines `begin` and `end` of `path` with `text`, atomically;
    exits with a one-line error if the file lacks either marker."""
    with open(path, encoding="utf-8") as f:
        document = f.read()
    if begin not in document or end not in document:
        sys.exit(f"{path} lacks the marker lines {begin!r} and {end!r}")
    head, rest = document.split(begin, 1)
    tail = rest.split(end, 1)[1]
    with open(path + ".tmp", "w", encoding="utf-8") as f:
        f.write(f"{head}{begin}\n{text}\n{end}{tail}")
    os.replace(path + ".tmp", path)


def check_between(path, begin, end, text):
    """Whether the block between the lines `begin` and `end` of `path` is exactly `text` (what
    `write_between` would write); exits with a one-line error if the file lacks either marker."""
    with open(path, encoding="utf-8") as f:
        document = f.read()
    if begin not in document or end not in document:
        sys.exit(f"{path} lacks the marker lines {begin!r} and {end!r}")
    block = document.split(begin, 1)[1].split(end, 1)[0]
    return block == f"\n{text}\n"

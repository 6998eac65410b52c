"""A run directory's progress.jsonl (docs/file-formats.md), read by the tools as the master
writes it: one JSON object per generation, a torn last line (a crash's) left out as the master
leaves it out, anything else unreadable an error."""

import json
import sys

from paper_maps import open_text


def read_jsonl(path):
    """The records of a JSON-lines file the project appends to (progress.jsonl, adaptation
    records), gzipped or not: a torn last line is dropped, an unreadable earlier line exits with
    its number."""
    with open_text(path) as f:
        text = f.read()
    whole = text[: text.rfind("\n") + 1]
    out = []
    for n, line in enumerate(whole.splitlines(), 1):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as e:
            sys.exit(f"line {n} of {path} is not a JSON record: {e}")
    return out


def pairs(records):
    """Consecutive records of one session with in-process workers only: the CPU time between
    them is what their evaluations cost in core-seconds."""
    for a, b in zip(records, records[1:]):
        if a["session_started"] == b["session_started"] and b["workers"] == b["local_workers"]:
            yield a, b


def core_seconds(records, offspring, keep=lambda a, b: True):
    """(core-seconds, evaluations) over the record pairs in one phase (offspring or random
    genomes) that `keep` accepts."""
    cpu = evaluations = 0.0
    for a, b in pairs(records):
        if (not a["random_phase"]) != offspring or (not b["random_phase"]) != offspring:
            continue
        if keep(a, b):
            cpu += b["process_cpu_seconds"] - a["process_cpu_seconds"]
            evaluations += b["evaluations"] - a["evaluations"]
    return cpu, evaluations

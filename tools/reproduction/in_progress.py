#!/usr/bin/env python3
"""Carries a map that outlasts a sitting from one checkout to the next: `save` copies what
`gaitmap-master resume` needs of a stopped run directory into the repository (its config, its
centroid file, its newest checkpoint, its log.dat, progress.jsonl and archive dumps gzipped),
`restore` puts it
back, byte for byte, so that `resume` (or `gaitmap-experiments maps`, which resumes interrupted
maps) goes on from the checkpoint.

    python3 tools/reproduction/in_progress.py save runs/part-c/maps/100-seed1 [RUN...]
    python3 tools/reproduction/in_progress.py restore 100-seed1 runs/part-c/maps/100-seed1
    python3 tools/reproduction/in_progress.py restore-all runs/part-c/maps

Stop the run first (SIGTERM: it writes a checkpoint and exits). Saved maps go to
reproduction-data/in-progress/NAME/, NAME the run directory's name; `restore-all` puts every
saved map back as MAPS/NAME, leaving those MAPS already holds. Standard library only.
"""

import argparse
import gzip
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
STORE = os.path.join(ROOT, "reproduction-data", "in-progress")
# Text files, gzipped in the store (besides the archive dumps, archive_N.dat); the rest are
# copied as they are.
GZIPPED = ("log.dat", "progress.jsonl", "changes.tsv")


def gzipped(name):
    return name in GZIPPED or (name.startswith("archive_") and name.endswith(".dat"))


def newest_checkpoint(run):
    names = sorted(n for n in os.listdir(run) if n.startswith("checkpoint-") and n.endswith(".bin"))
    return names[-1] if names else None


def write_atomically(path, data):
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def save(run, store):
    """Copies what resuming `run` needs into store/NAME; returns that folder."""
    checkpoint = newest_checkpoint(run)
    if checkpoint is None or not os.path.exists(os.path.join(run, "config.toml")):
        sys.exit(f"{run} holds no checkpoint and config.toml to carry: stop the run with SIGTERM first")
    out = os.path.join(store, os.path.basename(os.path.normpath(run)))
    os.makedirs(out, exist_ok=True)
    for name in os.listdir(out):
        os.remove(os.path.join(out, name))
    centroids = [n for n in os.listdir(run) if n.startswith("centroids_") and n.endswith(".dat")]
    for name in ["config.toml", checkpoint] + centroids:
        shutil.copyfile(os.path.join(run, name), os.path.join(out, name))
    for name in sorted(n for n in os.listdir(run) if gzipped(n)):
        path = os.path.join(run, name)
        if os.path.isfile(path):
            with open(path, "rb") as f:
                write_atomically(os.path.join(out, name + ".gz"), gzip.compress(f.read(), mtime=0))
    return out


def restore(saved, run):
    """Puts the saved map `saved` (a folder of the store) back as run directory `run`."""
    if os.path.exists(os.path.join(run, "config.toml")):
        sys.exit(f"{run} already holds a run: restore into a new directory")
    if not os.path.isdir(saved):
        sys.exit(f"no saved map at {saved}")
    os.makedirs(run, exist_ok=True)
    for name in sorted(os.listdir(saved)):
        src = os.path.join(saved, name)
        if name.endswith(".gz") and gzipped(name[:-3]):
            with open(src, "rb") as f:
                write_atomically(os.path.join(run, name[:-3]), gzip.decompress(f.read()))
        else:
            shutil.copyfile(src, os.path.join(run, name))


def restore_all(store, maps):
    """Restores every map saved in `store` as `maps`/NAME, except those `maps` already holds;
    returns the names restored."""
    restored = []
    for name in sorted(os.listdir(store)) if os.path.isdir(store) else []:
        run = os.path.join(maps, name)
        if os.path.exists(os.path.join(run, "config.toml")):
            print(f"{run}: already holds a run, left as it is", file=sys.stderr)
            continue
        restore(os.path.join(store, name), run)
        restored.append(name)
    return restored


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("save", help="copy stopped run directories' resumable state into the store")
    s.add_argument("runs", nargs="+", metavar="run")
    s.add_argument("--store", default=STORE)
    r = sub.add_parser("restore", help="put a saved map back as a run directory")
    r.add_argument("name")
    r.add_argument("run")
    r.add_argument("--store", default=STORE)
    a = sub.add_parser("restore-all", help="put every saved map back as a run directory in MAPS")
    a.add_argument("maps")
    a.add_argument("--store", default=STORE)
    args = ap.parse_args()
    if args.command == "save":
        for run in args.runs:
            print(f"saved in {save(run, args.store)}")
    elif args.command == "restore-all":
        for name in restore_all(args.store, args.maps):
            print(f"{os.path.join(args.maps, name)}: restored")
    else:
        restore(os.path.join(args.store, args.name), args.run)
        print(f"{args.run}: restored; continue it with gaitmap-master resume {args.run}")


if __name__ == "__main__":
    main()

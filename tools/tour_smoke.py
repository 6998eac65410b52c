#!/usr/bin/env python3
"""Runs the README as a reader does: its first command (the quick preset, in full), then every
command of its tour in the order the table lists them, each as written with only a budget cut
where a command would run for hours, all in one directory that stands for the checkout (its
`target/`, `tools/` and `deploy/` are the checkout's, its `runs/` starts empty). So a row that
is refused after the rows above it (a run directory already taken, a file not yet made) fails
here. Every command in the tour's "run" column must be one this script knows (and every one it
knows must still be in the tour), so the tour and its test cannot drift apart. CI runs it after
the release build.

    python3 tools/tour_smoke.py [--bin target/release]

Standard library only.
"""

import argparse
import os
import re
import shlex
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, ".."))

# Each tour command as the README writes it, and how the smoke test runs it: a function of the
# command's words (the binaries resolved), the directory it runs in and the binaries' directory,
# that returns nothing and raises on failure.
TOUR = {}


def tour(readme_command):
    def register(run):
        TOUR[readme_command] = run
        return run
    return register


def as_written(command, bin):
    """The words of a README command, its gaitmap binaries taken from `bin`."""
    words = shlex.split(command)
    name = os.path.basename(words[0])
    if name.startswith("gaitmap-"):
        words[0] = os.path.join(bin, name)
    return words


def run(args, cwd, env=None, timeout=900):
    """Runs a command to completion; its output is shown only when it fails."""
    started = time.time()
    done = subprocess.run(args, cwd=cwd, env=env, timeout=timeout,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if done.returncode != 0:
        sys.exit(f"failed ({done.returncode}): {' '.join(args)}\n{done.stdout}")
    print(f"  ok in {time.time() - started:.1f} s: {' '.join(args)}")
    return done.stdout


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@tour("target/release/gaitmap-master run --preset paper-20k --seed 1")
def build_a_map(words, cwd, bin):
    # 40 M evaluations as written; two batches here.
    run(words + ["--budget", "4780", "--no-http"], cwd)
    if not os.path.exists(os.path.join(cwd, "runs/paper-20k-seed1/archive_4780.dat")):
        sys.exit("the paper-20k run left no runs/paper-20k-seed1/archive_4780.dat")


@tour("target/release/gaitmap-master run --seed 2")
def watch_it_fill(words, cwd, bin):
    # The quick preset, cut short; while it runs, the page it announces must answer.
    master = subprocess.Popen(words + ["--budget", "3000"], cwd=cwd,
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    line = master.stdout.readline()
    match = re.search(r"live map page: (http://\S+)", line)
    if not match:
        master.kill()
        sys.exit(f"the quick run did not announce its page: {line!r}")
    with urllib.request.urlopen(match.group(1), timeout=10) as page:
        if b"gaitmap" not in page.read():
            sys.exit("the live map page is not the map page")
    rest = master.stdout.read()
    if master.wait(timeout=900) != 0 or "map built in runs/quick-seed2" not in rest:
        sys.exit(f"the quick run failed:\n{rest}")
    print(f"  ok: {' '.join(words)} (page {match.group(1)} answered)")


@tour("target/release/gaitmap-adapt run --map runs/quick-seed1/archive_10000.dat --failed-legs 2")
def adapt_to_a_failed_leg(words, cwd, bin):
    # The map the README's first command built.
    run(words, cwd)


@tour("target/release/gaitmap-adapt eval tripod --failed-legs 2 --replay walk.html")
def replay_the_walk(words, cwd, bin):
    run(words, cwd)
    if os.path.getsize(os.path.join(cwd, "walk.html")) < 100_000:
        sys.exit("the replay page is too small to hold a walk")


@tour("gaitmap-master run --preset paper-20k --seed 2 --listen 0.0.0.0:50051")
def spread_it_over_workers(words, cwd, bin):
    # A free port for the one the README names, which CI may have taken.
    port = free_port()
    env = dict(os.environ, GAITMAP_TOKEN="tour-smoke-token")
    words = [w.replace("50051", str(port)) for w in words]
    master = subprocess.Popen(words + ["--budget", "4780", "--no-http"], cwd=cwd, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    worker = as_written(f"gaitmap-worker --master http://127.0.0.1:{port}", bin)
    run(worker, cwd, env=env)
    out = master.communicate(timeout=600)[0]
    if master.returncode != 0 or "map built in runs/paper-20k-seed2" not in out:
        sys.exit(f"the master with a remote worker failed:\n{out}")
    print(f"  ok: the master on 0.0.0.0:{port} and a worker built the map")


@tour("gaitmap-worker --master http://MASTER-HOST:50051")
def the_worker(words, cwd, bin):
    pass  # run by spread_it_over_workers, against the master it starts


@tour("sbatch --ntasks=240 --time=48:00:00 deploy/slurm/gaitmap.sbatch runs/20k-1 --preset paper-20k --seed 1")
def run_it_on_a_cluster(words, cwd, bin):
    pass  # CI's Slurm test submits this script to a real one-node Slurm cluster


@tour("tools/reproduction/run.sh reproduction")
def reproduce_the_paper(words, cwd, bin):
    env = dict(os.environ, BIN=bin, SIZES="20,40", REPEATS="1", BUDGET="1500",
               BATCH="100", FLAGS="--duration 1")
    run(words, cwd, env=env)
    if not os.path.exists(os.path.join(cwd, "reproduction", "stats.md")):
        sys.exit("the reproduction left no stats.md")


@tour("target/release/gaitmap-adapt eval tripod --scenario S1")
def check_the_physics(words, cwd, bin):
    out = run(words, cwd)
    if out.count("\n") < 7:
        sys.exit(f"the S1 table has fewer than its 6 combinations:\n{out}")


def first_command(path):
    """The README's first command: the first line of its first code block."""
    with open(path, encoding="utf-8") as f:
        block = f.read().split("```sh\n", 1)[1].split("```", 1)[0]
    return next(l for l in block.splitlines() if l.strip() and not l.startswith("#"))


def readme_tour(path):
    """The backticked commands of the tour table's "run" column."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    section = text.split("## A short tour", 1)[1].split("\n## ", 1)[0]
    commands = []
    for line in section.splitlines():
        cells = line.split("|")
        if len(cells) > 3 and not set(cells[2].strip()) <= set("-"):
            commands += re.findall(r"`([^`]+)`", cells[2])
    # Backticked words that are not commands (a variable name, a phrase of the page).
    return [c for c in commands if " " in c and c != "live map page"]


def checkout_stand_in(bin):
    """A scratch directory that reads as the checkout: the checkout's target/, tools/ and
    deploy/ linked in (the binaries are the ones `bin` names), runs/ empty."""
    tmp = tempfile.mkdtemp(prefix="gaitmap-tour-")
    for name in ("tools", "deploy"):
        os.symlink(os.path.join(ROOT, name), os.path.join(tmp, name))
    os.makedirs(os.path.join(tmp, "target"))
    os.symlink(bin, os.path.join(tmp, "target", "release"))
    return tmp


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    args = ap.parse_args()
    bin = os.path.abspath(args.bin)
    readme = os.path.join(ROOT, "README.md")
    commands = readme_tour(readme)
    unknown = [c for c in commands if c not in TOUR]
    gone = [c for c in TOUR if c not in commands]
    if unknown or gone:
        for c in unknown:
            print(f"the README's tour runs a command this smoke test does not know: {c}")
        for c in gone:
            print(f"this smoke test knows a command the README's tour no longer has: {c}")
        sys.exit(1)
    first = first_command(readme)
    if first.split("#")[0].strip() != "cargo run --release -p gaitmap-master -- run":
        sys.exit(f"the README's first command is not the one this smoke test runs: {first}")
    tmp = checkout_stand_in(bin)
    started = time.time()
    try:
        # The first command, the quick preset in full; cargo finds the workspace through
        # --manifest-path, as it finds it from the checkout's root.
        print(first)
        run(["cargo", "run", "--quiet", "--release", "--manifest-path",
             os.path.join(ROOT, "Cargo.toml"), "-p", "gaitmap-master", "--", "run"], tmp)
        for command in commands:
            print(command)
            TOUR[command](as_written(command, bin), tmp, bin)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"the README's first command and the tour's {len(commands)} commands ran in "
          f"{time.time() - started:.0f} s")


if __name__ == "__main__":
    main()

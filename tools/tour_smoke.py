#!/usr/bin/env python3
"""Runs the commands of the README's tour, with budgets cut so that all of them take a few
minutes, in a scratch directory. Every command in the tour's "run" column must be one this
script knows (and every one it knows must still be in the tour), so the tour and its test
cannot drift apart. CI runs it after the release build.

    python3 tools/tour_smoke.py [--bin target/release]

Standard library only.
"""

import argparse
import os
import re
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
# scratch directory and the binaries' directory that returns nothing and raises on failure.
TOUR = {}


def tour(readme_command):
    def register(run):
        TOUR[readme_command] = run
        return run
    return register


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
def build_a_map(tmp, bin):
    run([f"{bin}/gaitmap-master", "run", "--preset", "paper-20k", "--seed", "1",
         "--budget", "4780", "--out", "runs/20k-1", "--no-http"], tmp)


@tour("target/release/gaitmap-master run")
def watch_it_fill(tmp, bin):
    # The quick preset, cut short; while it runs, the page it announces must answer.
    master = subprocess.Popen([f"{bin}/gaitmap-master", "run", "--budget", "3000"], cwd=tmp,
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
    if master.wait(timeout=900) != 0 or "map built in runs/quick-seed1" not in rest:
        sys.exit(f"the quick run failed:\n{rest}")
    print(f"  ok: target/release/gaitmap-master run (page {match.group(1)} answered)")


@tour("target/release/gaitmap-adapt run --map runs/quick-seed1/archive_10000.dat --failed-legs 2")
def adapt_to_a_failed_leg(tmp, bin):
    run([f"{bin}/gaitmap-adapt", "run", "--map", "runs/quick-seed1/archive_3000.dat",
         "--failed-legs", "2"], tmp)


@tour("target/release/gaitmap-adapt eval tripod --failed-legs 2 --replay walk.html")
def replay_the_walk(tmp, bin):
    run([f"{bin}/gaitmap-adapt", "eval", "tripod", "--failed-legs", "2", "--replay", "walk.html"], tmp)
    if os.path.getsize(os.path.join(tmp, "walk.html")) < 100_000:
        sys.exit("the replay page is too small to hold a walk")


@tour("gaitmap-master run --preset paper-20k --listen 0.0.0.0:50051")
def spread_it_over_workers(tmp, bin):
    port = free_port()
    env = dict(os.environ, GAITMAP_TOKEN="tour-smoke-token")
    master = subprocess.Popen([f"{bin}/gaitmap-master", "run", "--preset", "paper-20k",
                               "--budget", "4780", "--out", "runs/20k-workers", "--no-http",
                               "--listen", f"0.0.0.0:{port}"], cwd=tmp, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    run([f"{bin}/gaitmap-worker", "--master", f"http://127.0.0.1:{port}"], tmp, env=env)
    out = master.communicate(timeout=600)[0]
    if master.returncode != 0 or "map built in" not in out:
        sys.exit(f"the master with a remote worker failed:\n{out}")
    print(f"  ok: the master on 0.0.0.0:{port} and a worker built the map")


@tour("gaitmap-worker --master http://MASTER-HOST:50051")
def the_worker(tmp, bin):
    pass  # run by spread_it_over_workers, against the master it starts


@tour("sbatch --ntasks=240 --time=48:00:00 deploy/slurm/gaitmap.sbatch runs/20k-1 --preset paper-20k --seed 1")
def run_it_on_a_cluster(tmp, bin):
    pass  # CI's Slurm test submits this script to a real one-node Slurm cluster


@tour("tools/reproduction/run.sh reproduction")
def reproduce_the_paper(tmp, bin):
    env = dict(os.environ, BIN=os.path.abspath(bin), SIZES="20,40", REPEATS="1", BUDGET="1500",
               BATCH="100", FLAGS="--duration 1")
    run([os.path.join(ROOT, "tools/reproduction/run.sh"), "reproduction"], tmp, env=env)
    if not os.path.exists(os.path.join(tmp, "reproduction", "stats.md")):
        sys.exit("the reproduction left no stats.md")


@tour("target/release/gaitmap-adapt eval tripod --scenario S1")
def check_the_physics(tmp, bin):
    out = run([f"{bin}/gaitmap-adapt", "eval", "tripod", "--scenario", "S1"], tmp)
    if out.count("\n") < 7:
        sys.exit(f"the S1 table has fewer than its 6 combinations:\n{out}")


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


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    args = ap.parse_args()
    bin = os.path.abspath(args.bin)
    commands = readme_tour(os.path.join(ROOT, "README.md"))
    unknown = [c for c in commands if c not in TOUR]
    gone = [c for c in TOUR if c not in commands]
    if unknown or gone:
        for c in unknown:
            print(f"the README's tour runs a command this smoke test does not know: {c}")
        for c in gone:
            print(f"this smoke test knows a command the README's tour no longer has: {c}")
        sys.exit(1)
    tmp = tempfile.mkdtemp(prefix="gaitmap-tour-")
    started = time.time()
    try:
        for command in commands:
            print(command)
            TOUR[command](tmp, bin)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"the tour's {len(commands)} commands ran in {time.time() - started:.0f} s")


if __name__ == "__main__":
    main()

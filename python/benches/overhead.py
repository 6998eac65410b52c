"""What gaitmap.evaluate costs beyond the simulation itself, on the cheapest evaluations there
are: 10,000 infeasible genomes (the controller refuses them before any physics). Times
gaitmap.evaluate on them (best of 20, one and two threads), then the same genomes through the
simulation alone in Rust (`cargo bench -p gaitmap-common --bench walk_file`, the same simulator,
walk and thread pool), in one run, and prints the layer's share. Run from the repository root:

    python python/benches/overhead.py
"""

import os
import re
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import gaitmap

ROOT = Path(__file__).resolve().parents[2]

rng = np.random.default_rng(1)
pool = rng.random((12_000, gaitmap.GENOME_LENGTH))
# Feasibility does not depend on the walk's length: a short walk sorts the pool cheaply.
outcome = np.array(gaitmap.evaluate(pool, duration=0.01).outcome)
genomes = pool[outcome == "infeasible"][:10_000]
assert len(genomes) == 10_000, len(genomes)

python_ms = {}
for threads in (1, 2):
    calls = []
    for _ in range(20):
        started = time.perf_counter()
        gaitmap.evaluate(genomes, threads=threads)
        calls.append(time.perf_counter() - started)
    calls.sort()
    python_ms[threads] = calls[0] * 1e3
    print(f"gaitmap.evaluate, {threads} thread(s): 10,000 infeasible genomes in "
          f"{calls[0] * 1e3:.1f} ms at best of 20 (median {calls[10] * 1e3:.1f} ms)")

with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
    # repr keeps every bit, so Rust parses the very genomes Python walked.
    f.writelines(",".join(repr(float(g)) for g in row) + "\n" for row in genomes)
try:
    done = subprocess.run(
        ["cargo", "bench", "-q", "-p", "gaitmap-common", "--bench", "walk_file"],
        cwd=ROOT, env=dict(os.environ, GAITMAP_GENOMES=f.name),
        capture_output=True, text=True, check=True)
finally:
    os.unlink(f.name)
for line in done.stdout.splitlines():
    found = re.match(r"(\d) thread\(s\): \d+ genomes in ([\d.]+) ms", line)
    if found:
        threads, rust_ms = int(found[1]), float(found[2])
        share = (python_ms[threads] - rust_ms) / rust_ms * 100
        print(f"the simulation alone (Rust), {threads} thread(s): {rust_ms:.1f} ms; "
              f"the Python layer adds {share:+.2f} %")

"""What gaitmap.evaluate costs beyond the simulation itself, on the cheapest evaluations there
are: 10,000 infeasible genomes (the controller refuses them before any physics). Prints the
wall time per call and per genome; run it under perf to split that time between the
simulator and the layer around it:

    perf record -g -o overhead.data python python/benches/overhead.py
    perf report -i overhead.data --children --stdio | grep -E 'Simulator::evaluate|gaitmap::evaluate'
"""

import time

import numpy as np

import gaitmap

rng = np.random.default_rng(1)
pool = rng.random((12_000, gaitmap.GENOME_LENGTH))
# Feasibility does not depend on the walk's length: a short walk sorts the pool cheaply.
outcome = np.array(gaitmap.evaluate(pool, duration=0.01).outcome)
genomes = pool[outcome == "infeasible"][:10_000]
assert len(genomes) == 10_000, len(genomes)
for threads in (1, 2):
    calls = []
    for _ in range(20):
        started = time.perf_counter()
        gaitmap.evaluate(genomes, threads=threads)
        calls.append(time.perf_counter() - started)
    best = min(calls)
    print(f"{threads} thread(s): 10,000 infeasible genomes in {best * 1e3:.1f} ms at best of 20 "
          f"({best / 10_000 * 1e6:.2f} us each; median {sorted(calls)[10] * 1e3:.1f} ms)")

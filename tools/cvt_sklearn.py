#!/usr/bin/env python3
"""scikit-learn's k-means on the CVT benchmark's problem, to compare gaitmap's CVT against.

Uniform samples of [0, 1]^dim, `KMeans(init="k-means++", n_init=1)` with Lloyd's algorithm
and scikit-learn's default stop rule, timed; then the inertia as `cargo bench -p gaitmap-common
--bench cvt` reports it: the mean squared distance from 200,000 fresh uniform samples (not the
training ones) to their nearest centroid. A measuring tool only: nothing in the project's build,
tests or CI runs it. scikit-learn and numpy come from the Python package registry, e.g. in a
virtual environment: `python3 -m venv /tmp/skl && /tmp/skl/bin/pip install scikit-learn`.

    python3 tools/cvt_sklearn.py                          # k = 4,000 from 100,000 samples
    python3 tools/cvt_sklearn.py --k 40000 --samples 1000000   # the paper's map (hours)
"""

import argparse
import json
import time

import numpy as np
from sklearn.cluster import KMeans

FRESH_SAMPLES = 200_000


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--k", type=int, default=4000, help="centroids (default 4000)")
    parser.add_argument("--samples", type=int, default=100_000, help="training samples")
    parser.add_argument("--dim", type=int, default=6, help="dimension (default 6)")
    parser.add_argument("--seed", type=int, default=1, help="seed of samples and seeding")
    args = parser.parse_args()
    if args.k < 1 or args.samples < args.k or args.dim < 1:
        parser.error("need 1 <= k <= samples and dim >= 1")

    rng = np.random.default_rng(args.seed)
    samples = rng.random((args.samples, args.dim))
    started = time.perf_counter()
    kmeans = KMeans(
        n_clusters=args.k, init="k-means++", n_init=1, algorithm="lloyd", random_state=args.seed
    ).fit(samples)
    seconds = time.perf_counter() - started

    fresh = np.random.default_rng(args.seed + 1).random((FRESH_SAMPLES, args.dim))
    # `score` is minus the sum of squared distances to the nearest centroid.
    inertia = -kmeans.score(fresh) / FRESH_SAMPLES
    print(
        json.dumps(
            {
                "k": args.k,
                "samples": args.samples,
                "dim": args.dim,
                "seconds": round(seconds, 2),
                "iterations": int(kmeans.n_iter_),
                "inertia_on_fresh_samples": inertia,
            }
        )
    )


if __name__ == "__main__":
    main()

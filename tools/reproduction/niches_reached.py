#!/usr/bin/env python3
"""How many niches of one CVT the elites of other maps reach: each elite's descriptor placed in
the nearest centroid of CENTROIDS (the archive's own centroid columns are ignored), per archive
and pooled. It tells whether a map's empty niches are out of the robot's reach or only out of
its search's: Part C's 100-niche map against the niches Part B's maps' gaits land in.

    python3 tools/reproduction/niches_reached.py CENTROIDS ARCHIVE [ARCHIVE ...] [--duration S]

ARCHIVE is a text map (archive_N.dat, or gzipped): performance, centroid, descriptor, genome per
line, the descriptor as long as a centroid; its performance is metres walked in S seconds
(default 5, the maps' walk). Prints one line per archive and the pooled count.
Standard library only.
"""

import argparse
import sys

import paper_maps


def read_rows(path):
    """The rows of numbers of a whitespace-separated text file (gzipped if it ends in .gz)."""
    with paper_maps.open_text(path) as f:
        return [[float(v) for v in line.split()] for line in f if line.strip()]


def nearest(centroids, point):
    return min(range(len(centroids)),
               key=lambda i: sum((c - p) ** 2 for c, p in zip(centroids[i], point)))


def niches_reached(centroids, archive):
    """(elites, the niches of `centroids` their descriptors fall in, the best performance)."""
    dim = len(centroids[0])
    niches, best = set(), float("-inf")
    for row in archive:
        if len(row) < 1 + 2 * dim:
            sys.exit(f"error: an archive row has {len(row)} values, fewer than a performance, "
                     f"a centroid and a descriptor of {dim}")
        niches.add(nearest(centroids, row[1 + dim:1 + 2 * dim]))
        best = max(best, row[0])
    return len(archive), niches, best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("centroids")
    ap.add_argument("archives", nargs="+")
    ap.add_argument("--duration", type=float, default=5.0, help="seconds of each walk (default 5)")
    args = ap.parse_args()
    centroids = read_rows(args.centroids)
    if not centroids:
        sys.exit(f"error: {args.centroids} holds no centroids")
    pooled = set()
    for path in args.archives:
        elites, niches, best = niches_reached(centroids, read_rows(path))
        pooled |= niches
        print(f"{path}: {elites} elites in {len(niches)} of the {len(centroids)} niches; "
              f"best {best / args.duration:.3f} m/s")
    print(f"pooled: {len(pooled)} of the {len(centroids)} niches")


if __name__ == "__main__":
    main()

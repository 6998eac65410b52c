"""CVT-MAP-Elites on gaitmap's hexapod with pyribs: pyribs' archive, emitter and scheduler,
gaitmap's CVT (the centroids the master would use) and gaitmap's evaluation on all cores.
Prints the archive's progress; at the end it adapts the map to a failed leg with M-BOA.

    python python/examples/pyribs_map_elites.py [--niches 1000] [--iterations 50] [--batch 500]
        [--cluster http://MASTER:50051]

With the defaults (25,000 five-second walks) it takes about ten minutes on 2 cores. With
--cluster, every walk goes to the workers of a `gaitmap-master backend` (the token from
GAITMAP_TOKEN), with the same results.
"""

import argparse
import time

from ribs.archives import CVTArchive
from ribs.emitters import GaussianEmitter
from ribs.schedulers import Scheduler

import gaitmap


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--niches", type=int, default=1000)
    ap.add_argument("--iterations", type=int, default=50)
    ap.add_argument("--batch", type=int, default=500)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cluster", help="walk on this gaitmap-master backend's workers")
    args = ap.parse_args()
    evaluate = gaitmap.Cluster(args.cluster).evaluate if args.cluster else gaitmap.evaluate

    centroids = gaitmap.cvt(args.niches, 50 * args.niches, args.seed)
    archive = CVTArchive(solution_dim=gaitmap.GENOME_LENGTH, centroids=centroids,
                         ranges=[(0.0, 1.0)] * gaitmap.DESCRIPTOR_DIM, seed=args.seed)
    # Random genomes are 98.75 % infeasible: start from ones that walk.
    starts = gaitmap.random_walkers(2, seed=args.seed, evaluate=evaluate)
    print(f"{len(starts)} random genomes that walk")
    emitter = GaussianEmitter(archive, sigma=0.1, initial_solutions=starts,
                              bounds=[(0.0, 1.0)] * gaitmap.GENOME_LENGTH,
                              batch_size=args.batch, seed=args.seed)
    scheduler = Scheduler(archive, [emitter])
    started = time.time()
    for i in range(1, args.iterations + 1):
        solutions = scheduler.ask()
        walked = evaluate(solutions)
        scheduler.tell(walked.performance, walked.duty_factors)
        s = archive.stats
        print(f"iteration {i:3d}: {len(archive):5d} niches, best {s.obj_max / 5.0:.3f} m/s, "
              f"mean {s.obj_mean / 5.0:.3f} m/s, {time.time() - started:.0f} s")

    # The map pyribs built as a gaitmap map (its cells in the CVT's numbering), adapted to a
    # failed leg 1 as gaitmap-adapt would.
    data = archive.data()
    map_ = gaitmap.Map.from_arrays(centroids, data["objective"], data["measures"],
                                   data["solution"], niches=data["index"])
    mboa = gaitmap.Mboa(map_)
    while (trial := mboa.ask()) is not None:
        mboa.tell(float(evaluate(trial["genome"][None, :], failed_legs=[1]).performance[0]))
    candidate, niche, metres = mboa.best()
    print(f"with leg 1 failed, M-BOA found niche {niche} ({metres / 5.0:.3f} m/s) in "
          f"{len(mboa.trials)} trials: {mboa.stop_reason}")


if __name__ == "__main__":
    main()

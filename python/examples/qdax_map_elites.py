"""CVT-MAP-Elites on gaitmap's hexapod with QDax: QDax's repertoire, its Iso+LineDD emitter and
its MAP-Elites loop (through its ask/tell interface, so the walks run outside JAX), gaitmap's
CVT and gaitmap's evaluation on all cores. Prints the repertoire's progress; at the end it
turns the repertoire into a gaitmap map and adapts it to a failed leg with M-BOA.

    python python/examples/qdax_map_elites.py [--niches 1000] [--iterations 50] [--batch 500]

Needs qdax 0.5 (and its JAX, on the CPU here).
"""

import argparse
import functools
import time

import jax
import jax.numpy as jnp
import numpy as np
from qdax.core.emitters.mutation_operators import isoline_variation
from qdax.core.emitters.standard_emitters import MixingEmitter
from qdax.core.map_elites import MAPElites
from qdax.utils.metrics import default_qd_metrics

import gaitmap


def walk(genotypes, **settings):
    """gaitmap's evaluation of a JAX batch, as the fitnesses and descriptors QDax takes."""
    walked = gaitmap.evaluate(np.asarray(genotypes), **settings)
    return jnp.asarray(walked.performance), jnp.asarray(walked.duty_factors), walked


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--niches", type=int, default=1000)
    ap.add_argument("--iterations", type=int, default=50)
    ap.add_argument("--batch", type=int, default=500)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    centroids = gaitmap.cvt(args.niches, 50 * args.niches, args.seed)
    variation = functools.partial(isoline_variation, iso_sigma=0.01, line_sigma=0.2,
                                  minval=0.0, maxval=1.0)
    emitter = MixingEmitter(mutation_fn=None, variation_fn=variation, variation_percentage=1.0,
                            batch_size=args.batch)
    map_elites = MAPElites(scoring_function=None, emitter=emitter,
                           metrics_function=functools.partial(default_qd_metrics, qd_offset=0.0))

    # Random genomes are 98.75 % infeasible: start from ones that walk.
    genotypes = jnp.asarray(gaitmap.random_walkers(2, seed=args.seed))
    print(f"{len(genotypes)} random genomes that walk")
    fitnesses, descriptors, _ = walk(genotypes)
    key, init_key = jax.random.split(jax.random.key(args.seed))
    repertoire, emitter_state, _ = map_elites.init_ask_tell(
        genotypes=genotypes, fitnesses=fitnesses, descriptors=descriptors,
        centroids=jnp.asarray(centroids), key=init_key)
    started = time.time()
    for i in range(1, args.iterations + 1):
        key, ask_key = jax.random.split(key)
        genotypes, extra_info = map_elites.ask(repertoire, emitter_state, ask_key)
        fitnesses, descriptors, _ = walk(genotypes)
        repertoire, emitter_state, metrics = map_elites.tell(
            genotypes=genotypes, fitnesses=fitnesses, descriptors=descriptors,
            repertoire=repertoire, emitter_state=emitter_state, extra_info=extra_info)
        print(f"iteration {i:3d}: {int(metrics['coverage'] * args.niches / 100):5d} niches, "
              f"best {float(metrics['max_fitness']) / 5.0:.3f} m/s, "
              f"QD-score {float(metrics['qd_score']):.1f} m, {time.time() - started:.0f} s")

    # The repertoire as a gaitmap map (its filled cells, in the CVT's numbering), adapted to a
    # failed leg 1 as gaitmap-adapt would.
    fitness = np.asarray(repertoire.fitnesses).reshape(-1)
    filled = np.flatnonzero(np.isfinite(fitness))
    map_ = gaitmap.Map.from_arrays(centroids, fitness[filled].tolist(),
                                   np.asarray(repertoire.descriptors)[filled],
                                   np.asarray(repertoire.genotypes)[filled], niches=filled.tolist())
    mboa = gaitmap.Mboa(map_)
    while (trial := mboa.ask()) is not None:
        mboa.tell(float(gaitmap.evaluate(trial["genome"][None, :], failed_legs=[1]).performance[0]))
    candidate, niche, metres = mboa.best()
    print(f"a map of {len(map_)} niches; with leg 1 failed, M-BOA found niche {niche} "
          f"({metres / 5.0:.3f} m/s) in {len(mboa.trials)} trials: {mboa.stop_reason}")


if __name__ == "__main__":
    main()

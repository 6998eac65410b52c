"""gaitmap for Python: the hexapod of "Evolving Gaits for Damage Control in a Hexapod Robot"
(Mailer, Nitschke, Raw, GECCO 2021) as gaitmap simulates it, its behaviour-performance maps,
the CVT and M-BOA, for Python's quality-diversity libraries (pyribs and QDax: see the examples).

* ``evaluate(genomes, *, failed_legs=(), duration=5.0, threads=None)``: an ``(n, 32)`` array
  of genes in [0, 1] walked on all cores with the GIL released; the same bits as
  ``gaitmap-adapt eval``.
* ``Cluster(url, token=...)``: the same ``evaluate`` on a gaitmap cluster (a master started
  with ``gaitmap-master backend`` and its workers).
* ``cvt(k, samples, seed)``: the centroids ``gaitmap-master cvt`` computes.
* ``Map.load(path, centroids=None)``: every map file gaitmap writes (and the paper's code
  wrote), as arrays; ``Map.save`` writes it back.
* ``Mboa(map, preset="mailer2021")``: ``ask()`` for the next trial, ``tell(metres)`` what it
  walked, the decisions of ``gaitmap-adapt run``.
* ``random_walkers(count, seed=...)``: uniform random genomes that complete a walk, to start
  another library's archive from (about 1 in 2,500 random genomes does).
"""

import numpy as _np

from ._gaitmap import Cluster, Evaluations, Map, Mboa, cvt, evaluate

GENOME_LENGTH = 32
"""Genes per genome."""

DESCRIPTOR_DIM = 6
"""Values per descriptor: each leg's duty factor."""



def random_walkers(count, *, seed, batch=2000, evaluate=evaluate):
    """At least `count` uniform random genomes (an (n, 32) array) that complete a 5-s
    map-building walk, drawn `batch` at a time from numpy's generator seeded with `seed` and
    walked with `evaluate` (`Cluster(url).evaluate` walks them on a cluster). Random genomes
    are 98.75 % infeasible and most of the rest collide at once, so an archive started from
    plain random genomes holds almost nothing that walks."""
    rng = _np.random.default_rng(seed)
    found = _np.empty((0, GENOME_LENGTH))
    while len(found) < count:
        genomes = rng.random((batch, GENOME_LENGTH))
        walked = evaluate(genomes)
        found = _np.vstack([found, genomes[_np.array(walked.outcome) == "completed"]])
    return found


__all__ = ["Cluster", "Evaluations", "Map", "Mboa", "cvt", "evaluate", "random_walkers",
           "GENOME_LENGTH", "DESCRIPTOR_DIM"]

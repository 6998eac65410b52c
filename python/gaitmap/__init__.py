"""gaitmap for Python: the hexapod of "Evolving Gaits for Damage Control in a Hexapod Robot"
(Mailer, Nitschke, Raw, GECCO 2021) as gaitmap simulates it, its behaviour-performance maps,
the CVT and M-BOA, for Python's quality-diversity libraries (pyribs, QDax, pymap_elites).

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
"""

from ._gaitmap import Cluster, Evaluations, Map, Mboa, cvt, evaluate

GENOME_LENGTH = 32
"""Genes per genome."""

DESCRIPTOR_DIM = 6
"""Values per descriptor: each leg's duty factor."""

__all__ = ["Cluster", "Evaluations", "Map", "Mboa", "cvt", "evaluate", "GENOME_LENGTH", "DESCRIPTOR_DIM"]

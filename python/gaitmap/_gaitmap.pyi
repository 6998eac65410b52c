from os import PathLike
from typing import Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]

class Evaluations:
    """The results of `evaluate` and `Cluster.evaluate`, one entry per genome, in the genomes'
    order."""

    speed: npt.NDArray[np.float64]
    """Metres per second walked along x (0 unless the walk completed)."""
    performance: npt.NDArray[np.float64]
    """Metres walked along x in the evaluation (the map's performance)."""
    duty_factors: npt.NDArray[np.float64]
    """(n, 6): the share of steps each foot touched the ground (zeros unless completed)."""
    outcome: list[str]
    """How each walk ended: "completed", "collided", "infeasible" or "non-finite"."""
    step: npt.NDArray[np.int64]
    """The physics step (from 0) after which a walk stopped; -1 for one that did not."""
    def __len__(self) -> int: ...

def evaluate(
    genomes: npt.ArrayLike,
    *,
    failed_legs: Sequence[int] = (),
    duration: float = 5.0,
    threads: Optional[int] = None,
) -> Evaluations:
    """Walks an (n, 32) array of genomes: the map-building evaluation without failed legs (any
    self-collision or body-ground contact ends it), the damaged robot with them (legs 1-6)."""

class Cluster:
    """A gaitmap master started with `gaitmap-master backend` and its workers: the same
    `evaluate` as in-process, walked on the workers (the same bits)."""

    def __init__(
        self,
        url: str,
        *,
        token: Optional[str] = None,
        token_file: Optional[_Path] = None,
        tls_ca: Optional[_Path] = None,
    ) -> None:
        """Connects to `url` (http://host:port, or https:// with `tls_ca`, the CA certificate
        that signed the master's). The token is `token`, else the contents of `token_file`,
        else the GAITMAP_TOKEN environment variable, else none. Raises ConnectionError when the
        master cannot be reached."""
    @property
    def url(self) -> str:
        """The master's address."""
    def evaluate(
        self,
        genomes: npt.ArrayLike,
        *,
        failed_legs: Sequence[int] = (),
        duration: float = 5.0,
    ) -> Evaluations:
        """Walks an (n, 32) array of genomes on the cluster, as `gaitmap.evaluate` does; a batch
        larger than 10,000 genomes goes out as several calls at once. Raises ValueError for bad
        genomes or settings, PermissionError for a wrong token, ConnectionError when the master
        is gone."""

def cvt(
    k: int, samples: int, seed: int, *, dim: int = 6, threads: Optional[int] = None
) -> npt.NDArray[np.float64]:
    """The (k, dim) centroids `gaitmap-master cvt --niches k --samples N --seed S` computes."""

class Map:
    """A behaviour-performance map; every array lists the filled niches in ascending order."""

    @staticmethod
    def load(path: _Path, centroids: Optional[_Path] = None) -> "Map":
        """Reads a binary gaitmap archive or a reference text map (with its centroid file its
        niches get their CVT numbers; without, they are numbered by line)."""
    @staticmethod
    def from_arrays(
        centroids: npt.ArrayLike,
        performance: Sequence[float],
        descriptors: npt.ArrayLike,
        genomes: npt.ArrayLike,
        niches: Optional[Sequence[int]] = None,
    ) -> "Map":
        """A map over the CVT `centroids` (k, dim) holding one elite per row of `performance`,
        `descriptors` (n, dim) and `genomes` (n, 32): in the niche `niches` gives, or without it
        the niche nearest the descriptor (the better of two for one niche kept). Another
        library's archive (pyribs' `CVTArchive`: its centroids and data) becomes a gaitmap map
        for `Mboa` and `save`. Raises ValueError for mismatched shapes, a niche out of range or
        given twice, or a gene outside [0, 1]."""
    def save(self, path: _Path, format: str = "text") -> None:
        """Writes the map atomically: "text" (45 columns) or "binary" (needs the whole CVT)."""
    def __len__(self) -> int: ...
    niche_count: int
    """Niches of the CVT, filled or not."""
    niches: npt.NDArray[np.uint32]
    """The filled niches' numbers, ascending; every other array follows this order."""
    performance: npt.NDArray[np.float64]
    """Each elite's performance (m walked in its evaluation)."""
    centroids: npt.NDArray[np.float64]
    """(n, 6): each elite's niche centroid."""
    descriptors: npt.NDArray[np.float64]
    """(n, 6): each elite's measured descriptor (duty factors)."""
    genomes: npt.NDArray[np.float64]
    """(n, 32): each elite's genome."""
    cvt_centroids: Optional[npt.NDArray[np.float64]]
    """(niche_count, 6): every centroid of the CVT, or None for a text map loaded without its
    centroid file."""

class Trial(TypedDict):
    """What `Mboa.ask` returns: the trial to run next."""

    candidate: int
    """The elite's position in the map's arrays."""
    niche: int
    """Its niche."""
    genome: npt.NDArray[np.float64]
    """(32,): the gait to walk."""
    predicted: float
    """What the Gaussian process expects it to walk, m."""

class Mboa:
    """M-BOA over a map: the decisions of `gaitmap-adapt run`, one trial at a time."""

    def __init__(self, map: Map, preset: str = "mailer2021") -> None:
        """The search over `map` with a preset's settings: "mailer2021" (the paper's code) or
        "cully2015". Raises ValueError for another preset or an empty map."""
    def ask(self) -> Optional[Trial]:
        """The next trial, or None once the search has stopped."""
    def tell(self, measured: float) -> None:
        """What the trial asked for walked: metres, in a trial as long as the map's evaluations."""
    stopped: bool
    """Whether the search has stopped."""
    stop_reason: Optional[str]
    """Why it stopped, in the words of `gaitmap-adapt run`; None while it goes on."""
    trials: list[tuple[int, int, float]]
    """(candidate, niche, metres measured) of every trial told, in order."""
    def best(self) -> Optional[tuple[int, int, float]]:
        """The trial that walked farthest, as (candidate, niche, metres); None before any."""

"""The optimisers of falsification, behind one ask-and-tell protocol (:class:`Optimizer`).

CMA-ES of ``cma`` (N. Hansen's reference implementation: pure Python and numpy, seeded,
ask-and-tell, so the process pool or Ray can evaluate a generation at once; :class:`CMA`), or
``optimizer="random"`` (Gaussian samples of the same spread, :class:`RandomSearch`) as a
baseline. nevergrad was not chosen: its CMA wraps ``cma`` itself, and it brings more
dependencies. A converged CMA-ES restarts with twice the population (IPOP).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

OPTIMIZERS = ("cma", "random")
"""The optimisers' names: CMA-ES (:class:`CMA`), random search (:class:`RandomSearch`)."""
SIGMA0 = 0.3
"""Initial spread of CMA-ES (and of random search) in the vector space (x = 0: the env's own
motion; 0.3 moves the palm by up to about 0.15 m per via-point at one sigma)."""


class Optimizer(Protocol):
    """Ask for a generation of vectors, tell their robustness (lower is better)."""

    restarts: int
    """How many times the optimiser has restarted."""

    def ask(self) -> list[np.ndarray]:
        """The next generation's vectors."""
        ...

    def tell(self, X: list[np.ndarray], f: list[float]) -> None:
        """The robustness ``f`` of the vectors ``X`` (those asked; a generation cut short by
        the budget may be told or ignored)."""
        ...


def make_optimizer(optimizer: str, size: int, seed: int, popsize: int | None) -> Optimizer:
    """The optimiser named ``optimizer`` (:data:`OPTIMIZERS`) over vectors of ``size``,
    seeded by ``seed``, with ``popsize`` vectors per generation (None: CMA-ES's
    4 + 3 ln ``size``)."""
    if optimizer == "random":
        return RandomSearch(size, seed, popsize)
    return CMA(size, seed, popsize)


def _default_popsize(size: int) -> int:
    """CMA-ES's default population, 4 + 3 ln ``size``."""
    return 4 + int(3 * math.log(size))


class RandomSearch:
    """Gaussian samples of spread :data:`SIGMA0` around the env's own motion (x = 0), a
    generation at a time; what it is told changes nothing."""

    def __init__(self, size: int, seed: int, popsize: int | None) -> None:
        self.rng = np.random.default_rng(seed)
        self.size = size
        self.popsize = popsize or _default_popsize(size)
        self.restarts = 0

    def ask(self) -> list[np.ndarray]:
        return list(self.rng.normal(0.0, SIGMA0, (self.popsize, self.size)))

    def tell(self, X: list[np.ndarray], f: list[float]) -> None:
        pass


class CMA:
    """CMA-ES (``cma.CMAEvolutionStrategy``) from x = 0 with spread :data:`SIGMA0`, restarted
    with twice the population when it converges (IPOP); a generation cut short is not told."""

    def __init__(self, size: int, seed: int, popsize: int | None) -> None:
        self.size, self.seed, self.restarts = size, seed, 0
        self.popsize = popsize
        self._start()

    def _start(self) -> None:
        import cma

        options = {"seed": self.seed * 1009 + self.restarts + 1,  # cma: 0 means time-seeded
                   "verbose": -9, "verb_log": 0, "verb_disp": 0, "tolfun": 1e-6}
        if self.popsize:
            options["popsize"] = self.popsize * 2**self.restarts
        elif self.restarts:
            options["popsize"] = _default_popsize(self.size) * 2**self.restarts
        self.es = cma.CMAEvolutionStrategy(np.zeros(self.size), SIGMA0, options)

    @property
    def population(self) -> int:
        """Vectors per generation now."""
        return int(self.es.popsize)

    def ask(self) -> list[np.ndarray]:
        if self.es.stop():
            self.restarts += 1
            self._start()
        return [np.asarray(x, dtype=float) for x in self.es.ask()]

    def tell(self, X: list[np.ndarray], f: list[float]) -> None:
        if len(X) == self.es.popsize:
            self.es.tell(X, f)

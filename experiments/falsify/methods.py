"""The falsifier's search methods over the unit box, independent of what a candidate is.

:func:`run_search` asks a method for generations of box vectors, has ``score`` evaluate a whole
generation (in parallel, in any order) and tells the method the scores in candidate order, until
``budget`` evaluations are spent (a last, partial generation is evaluated but not told).

- ``cmaes``: CMA-ES (pycma) on the objective (the falsifier's original search).
- ``cmame``: CMA-ES ranking by improvement of the hazard archive first (a new kind, then an
  improved elite, then the objective), and restarting from a random improving candidate when a
  whole generation left the archive unchanged: the improvement emitter of CMA-ME (Fontaine et
  al. 2020, arXiv:1912.02400), one emitter.
- ``random``: uniform samples of the box from ``numpy.random.default_rng(seed)``, in
  generations of the same size (the baseline the falsification benchmarks report against).

pycma samples from numpy's legacy global generator; it is saved and restored around every call
(:func:`own_global_rng`), so a seed and a budget give the same search whatever else runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

from fenceless.experiments.errors import ScenarioError

METHODS = ("cmaes", "cmame", "random")
"""The search methods, the default first."""

CRITERIA = ("moving_contact", "body_limit")
"""What counts as a failure: any moving contact, or a contact over ISO/TS 15066's body limit
(``fenceless.experiments.falsify.search.criterion_objective``)."""

RANK_STEP = 1e6
"""``cmame``: the archive status is worth this much objective [m] (a lexicographic rank)."""


@dataclass(frozen=True)
class Scored:
    """One candidate's result.

    Attributes:
        objective: minimised [m] (failed evaluations: a large value).
        margin_m: the plain margin [m], or None (the evaluation failed).
        falsified: the candidate met the failure criterion.
        archive_status: what it did to the hazard archive (0 none, 1 improved, 2 new kind).
    """

    objective: float
    margin_m: float | None
    falsified: bool
    archive_status: int = 0


@contextmanager
def own_global_rng(state: list[Any]) -> Iterator[None]:
    """Run with numpy's global generator in ``state[0]`` (updated on exit), then restore it.

    pycma samples from the legacy global generator (hence the legacy calls here)."""
    saved = np.random.get_state()  # noqa: NPY002
    np.random.set_state(state[0])  # noqa: NPY002
    try:
        yield
    finally:
        state[0] = np.random.get_state()  # noqa: NPY002
        np.random.set_state(saved)  # noqa: NPY002


def first_failure(scores: Sequence[Scored]) -> int | None:
    """The 1-based evaluation of the first falsifying candidate, or None."""
    return next((k + 1 for k, s in enumerate(scores) if s.falsified), None)


def default_popsize(n: int) -> int:
    """CMA-ES's default population, ``4 + floor(3 ln n)``."""
    return 4 + int(3 * math.log(n))


def _cma(n: int, mean: Sequence[float], sigma0: float, popsize: int | None, rng: list[Any]) -> Any:
    import cma

    opts: dict[str, Any] = {
        "bounds": [0.0, 1.0],
        "seed": np.nan,  # pycma must not reseed the global generator: own_global_rng does
        "verbose": -9,
        "verb_log": 0,
        "verb_disp": 0,
    }
    if popsize is not None:
        opts["popsize"] = popsize
    with own_global_rng(rng):
        return cma.CMAEvolutionStrategy(list(mean), sigma0, opts)


def run_search(
    method: str,
    n: int,
    budget: int,
    seed: int,
    score: Callable[[list[np.ndarray]], list[Scored]],
    *,
    popsize: int | None = None,
    sigma0: float = 0.3,
    on_generation: Callable[[int], Any] | None = None,
) -> list[Scored]:
    """Search the box ``[0, 1]^n``; the scores of every evaluation in order.

    Raises:
        ScenarioError: an unknown method.
    """
    if method not in METHODS:
        raise ScenarioError(f"--method {method!r}: expected one of {', '.join(METHODS)}")
    rng_state = [np.random.RandomState(seed).get_state()]
    gen = np.random.default_rng(seed)
    size = popsize if popsize is not None else default_popsize(n)
    es = _cma(n, n * [0.5], sigma0, popsize, rng_state) if method != "random" else None
    out: list[Scored] = []
    improvers: list[np.ndarray] = []
    while len(out) < budget:
        if es is None:
            population = list(gen.random((size, n)))
        else:
            with own_global_rng(rng_state):
                population = [np.asarray(x, dtype=float) for x in es.ask()]
        m = min(len(population), budget - len(out))
        scores = score([np.clip(x, 0.0, 1.0) for x in population[:m]])
        out += scores
        if on_generation is not None:
            on_generation(len(out))
        if es is None or m < len(population):
            continue
        values = [s.objective for s in scores]
        if method == "cmame":
            values = [s.objective - RANK_STEP * s.archive_status for s in scores]
            improvers += [x for x, s in zip(population, scores, strict=True) if s.archive_status]
        with own_global_rng(rng_state):
            es.tell(population, values)
        if method == "cmame" and improvers and not any(s.archive_status for s in scores):
            start = np.clip(improvers[int(gen.integers(len(improvers)))], 0.0, 1.0)
            es = _cma(n, start, sigma0, popsize, rng_state)
    return out

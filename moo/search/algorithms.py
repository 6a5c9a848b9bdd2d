"""The search algorithms a run may use, by name: pymoo's, each built the one way cedo runs it.

Every algorithm starts from a Latin hypercube sample (LHS), eliminates duplicate designs and
handles the constraints as pymoo's survival does (any feasible design before any infeasible
one, infeasible ones by their total violation). They differ in how they rank the feasible ones:

- ``nsga2``: NSGA-II (Deb et al. 2002), non-dominated sorting and crowding distance;
- ``nsga3``: NSGA-III (Deb & Jain 2014), non-dominated sorting and niching on Das-Dennis
  reference directions, as many as fit in the population;
- ``smsemoa``: SMS-EMOA (Beume et al. 2007), non-dominated sorting, then the least
  hypervolume contribution out; here with a whole population of offspring a generation
  (pymoo's default), so that a generation is still evaluated in parallel;
- ``agemoea2``: AGE-MOEA2 (Panichella 2022), non-dominated sorting and the front's
  estimated geometry.

The operators are pymoo's defaults for each (simulated binary crossover, polynomial mutation).
"""

from __future__ import annotations

from math import comb
from typing import TYPE_CHECKING

import numpy as np

from kinematics.errors import check_choice

from ..algorithm_names import ALGORITHMS, DEFAULT_ALGORITHM

if TYPE_CHECKING:
    from pymoo.core.algorithm import Algorithm

__all__ = ["ALGORITHMS", "DEFAULT_ALGORITHM", "LABELS", "build_algorithm", "label", "reference_directions"]

LABELS = {"nsga2": "NSGA-II", "nsga3": "NSGA-III", "smsemoa": "SMS-EMOA", "agemoea2": "AGE-MOEA2"}


def label(name: object) -> str:
    """How a report names an algorithm (a recorded name it does not know: "?")."""
    return LABELS.get(name, "?") if isinstance(name, str) else "?"


def reference_directions(n_obj: int, pop_size: int) -> np.ndarray:
    """Das-Dennis directions (k, n_obj) for NSGA-III: the most partitions whose k directions fit
    in the population (at least one partition)."""
    from pymoo.util.ref_dirs import get_reference_directions

    partitions = 1
    while n_obj > 1 and comb(partitions + 1 + n_obj - 1, n_obj - 1) <= pop_size:
        partitions += 1
    return get_reference_directions("das-dennis", n_obj, n_partitions=partitions)


def build_algorithm(name: str, pop_size: int, n_obj: int) -> Algorithm:
    """A fresh pymoo algorithm ``name`` (one of ``ALGORITHMS``) with ``pop_size`` designs a
    generation, for ``n_obj`` objectives; seeded later, by ``setup``."""
    from pymoo.operators.sampling.lhs import LHS

    name = check_choice("algorithm", name, ALGORITHMS)
    common = {"pop_size": pop_size, "sampling": LHS(), "eliminate_duplicates": True}
    if name == "nsga2":
        from pymoo.algorithms.moo.nsga2 import NSGA2

        return NSGA2(**common)
    if name == "nsga3":
        from pymoo.algorithms.moo.nsga3 import NSGA3

        return NSGA3(ref_dirs=reference_directions(n_obj, pop_size), **common)
    if name == "smsemoa":
        from pymoo.algorithms.moo.sms import SMSEMOA

        return SMSEMOA(**common)
    from pymoo.algorithms.moo.age2 import AGEMOEA2

    return AGEMOEA2(**common)

"""The seeding rule of every run: a random stream is named by a key of integers.

Stream ``key`` of a run seeded ``seed`` is
``default_rng(SeedSequence(seed, spawn_key=key))`` (:func:`stream`); a seed
handed on to a piece of work (an experiment's work unit, a tuner run) is the
same sequence's first 63 bits (:func:`derived_seed`).  A result therefore
depends only on the run seed and the names of the streams it reads, never on
the order or the process in which the work was done.

Keys in use:

==========================  =====================================================
``(0, t)``                  trial ``t``'s realisation (``simulate``, the tuner)
``(1, t, crc32(name))``     agent ``name``'s own draws on trial ``t``
``(4,)``                    the tuner's bootstrap resamples
``(5, k, t)``               the tuner's robustness realisations at factor ``k``
``(6,)``                    the gain predictor's utility trees
``(8,)``                    the seed of a ``lambda=auto`` tuning (32 bits)
``(9, t)``                  world ``t`` of the prior drawn to order waypoints
experiment keys             :mod:`terrainnav.experiments.units` (realisation
                            blocks drawn in turn from one stream, unit seeds)
==========================  =====================================================
"""

from __future__ import annotations

import zlib

import numpy as np

#: First key of a trial's realisation stream.
REALIZATION = 0
#: First key of an agent's stream on a trial.
AGENT = 1


def sequence(seed: int, *key: int) -> np.random.SeedSequence:
    """The ``SeedSequence`` of stream ``key`` of a run seeded ``seed``."""
    return np.random.SeedSequence(int(seed), spawn_key=tuple(int(k) for k in key))


def stream(seed: int, *key: int) -> np.random.Generator:
    """The generator of stream ``key`` of a run seeded ``seed``.

    >>> a, b = stream(0, 1, 2).random(), stream(0, 2, 1).random()
    >>> a == stream(0, 1, 2).random() and a != b
    True
    """
    return np.random.default_rng(sequence(seed, *key))


def derived_seed(seed: int, *key: int) -> int:
    """A 63-bit seed for the piece of work named ``key`` of a run seeded ``seed``.

    >>> derived_seed(0, 1, 2) == derived_seed(0, 1, 2) != derived_seed(0, 2, 1)
    True
    """
    return int(sequence(seed, *key).generate_state(1, np.uint64)[0] >> np.uint64(1))


def realization_rng(seed: int, trial: int) -> np.random.Generator:
    """Trial ``trial``'s realisation stream: ``stream(seed, 0, trial)``."""
    return stream(seed, REALIZATION, trial)


def agent_rng(seed: int, trial: int, name: str) -> np.random.Generator:
    """Agent ``name``'s stream on trial ``trial``: ``stream(seed, 1, trial, crc32(name))``.

    Keyed by the name, so an agent's result on a trial does not depend on which
    other agents fly it, or in which order.
    """
    return stream(seed, AGENT, trial, zlib.crc32(name.encode()))

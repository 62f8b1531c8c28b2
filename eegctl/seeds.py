"""Random streams, derived one way everywhere (numpy ``SeedSequence`` spawning).

Every function of eegctl that draws takes ``random_state`` (an int, a ``SeedSequence``, a
``Generator`` or None) and turns it into generators here, so the seed scheme recorded in a
result is the scheme that ran.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence

import numpy as np

__all__ = ["RandomState", "CHANNEL_SEED_SCHEME", "channel_seed", "spawn"]

RandomState = int | np.random.SeedSequence | np.random.Generator | None

CHANNEL_SEED_SCHEME = "numpy SeedSequence(seed, spawn_key=(crc32(channel label),)) per channel"


def spawn(random_state: RandomState | Sequence[RandomState], n: int) -> list[np.random.Generator]:
    """``n`` independent generators drawn from ``random_state``.

    A sequence of ``n`` seeds or generators gives one generator each (``default_rng`` of each
    entry); a ``Generator`` is split with ``Generator.spawn``; an int, a ``SeedSequence`` or None
    with ``SeedSequence.spawn``.
    """
    if isinstance(random_state, list | tuple):
        if len(random_state) != n:
            raise ValueError(f"random_state has {len(random_state)} entries for {n} streams")
        return [np.random.default_rng(r) for r in random_state]
    if isinstance(random_state, np.random.Generator):
        return list(random_state.spawn(n))
    if isinstance(random_state, np.random.SeedSequence):
        seq = random_state
    else:
        seq = np.random.SeedSequence(random_state)  # type: ignore[arg-type]
    return [np.random.default_rng(s) for s in seq.spawn(n)]


def channel_seed(seed: int, name: str) -> np.random.SeedSequence:
    """The random stream of channel ``name``: keyed by the label, so a channel gets the same
    stream whichever other channels run with it (``eegctl control`` reproduces ``eegctl
    identify``'s diagnostics of its channel)."""
    return np.random.SeedSequence(seed, spawn_key=(zlib.crc32(name.encode("utf-8")),))

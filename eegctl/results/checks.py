"""The model checks of a channel in a result (``channels.NAME.checks`` in ``result.json``).

The typed findings are defined beside the checks that compute them
(:mod:`eegctl.evaluate.check_types`, the layer that produces them) and are the results
layer's names here, as :class:`~eegctl.identify.diagnostics.DiagnosticsSummary` is for the
diagnostics.
"""

from __future__ import annotations

from eegctl.evaluate.check_types import (
    MISSES_RHYTHM,
    SPECTRUM_VERDICTS,
    ConditionalMoments,
    MarkovCheck,
    ModelChecks,
    PawulaCheck,
    PredictiveCheck,
    SpectrumCheck,
)

__all__ = [
    "ModelChecks",
    "SpectrumCheck",
    "PredictiveCheck",
    "MarkovCheck",
    "PawulaCheck",
    "ConditionalMoments",
    "MISSES_RHYTHM",
    "SPECTRUM_VERDICTS",
]

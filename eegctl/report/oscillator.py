"""Report content of the oscillator model class (issue 13): one block group per channel.

Called from the channel section of :mod:`eegctl.report.identify` (one line there); reads the
typed :class:`~eegctl.results.oscillator.OscillatorFit` only.
"""

from __future__ import annotations

from typing import Any

from eegctl.results.identify import ChannelFit

__all__ = ["oscillator_blocks"]


def _coef_rows(d: ChannelFit) -> list[dict[str, Any]]:
    o = d.oscillator
    assert o is not None
    return [
        {"term of F": name, "coefficient": c, "uncorrected finite-difference": n, "kept by the Lasso": "yes" if s else "no"}
        for name, c, n, s in zip(o.force_terms, o.force_coef, o.correction.naive_force, o.selected, strict=True)
    ] + [
        {"term of F": f"G^2: {name}", "coefficient": c, "uncorrected finite-difference": n, "kept by the Lasso": "-"}
        for name, c, n in zip(o.diff2_terms, o.diff2_coef, o.correction.naive_diff2, strict=True)
    ]


def _lines(d: ChannelFit) -> list[str]:
    o = d.oscillator
    assert o is not None
    c = o.correction
    out = []
    if d.selection is not None:
        out.append(f"Model class kept (auto): {d.selection.kept}: {d.selection.reason}. Method: {d.selection.method}.")
    else:
        out.append(f"Model class of this channel: {d.model_class}.")
    if o.natural_hz is not None:
        kind = "self-excited (negative damping at the origin: a limit cycle is possible)" if o.damping_rate < 0 else "damped at the origin"
        out.append(f"Linear part: natural frequency {o.natural_hz:.3g} Hz, damping rate {o.damping_rate:.3g} 1/s, {kind}.")
    else:
        out.append("Linear part: no restoring force at the origin (dF/dx >= 0).")
    mismatch = "not finite" if c.mismatch is None else f"{c.mismatch:.2g}"
    state = ("converged" if c.converged else
             f"did not converge (relative mismatch {mismatch}: the class does not reproduce this channel's "
             "short-lag statistics, so its coefficients are a best effort)")
    if c.mismatch is None and c.iterations == 0:
        out.append(f"Finite-dt correction: {c.method}; a direct fit, no iterations.")
    else:
        out.append(f"Finite-dt correction: {c.method}; {c.iterations} iterations, {state}.")
    out.append(f"Note: {o.embedding_note}.")
    return out


def oscillator_blocks(sec: Any, ch: str, d: ChannelFit) -> None:
    """Add the oscillator fit of channel ``ch`` to its report section ``sec`` (nothing when
    the oscillator class was not fitted)."""
    if d.oscillator is None:
        return
    sec.equation("\n".join(d.oscillator.equations))
    sec.bullets(_lines(d))
    sec.table(_coef_rows(d), caption=f"{ch}: oscillator dx = v dt, dv = F(x, v) dt + G dW (v: embedding coordinate)")

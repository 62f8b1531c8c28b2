"""eegctl.report: one self-contained HTML report system for every command.

- :class:`eegctl.report.html.Report`: the page builder (summary, sections, tables, figures,
  CSV exports, configuration and provenance), written atomically.
- :mod:`eegctl.report.style`: one figure style (:func:`~eegctl.report.style.figure`,
  :data:`~eegctl.report.style.PALETTE`, :func:`~eegctl.report.style.kde_plot`).
- :func:`eegctl.report.render.render_result`: re-render a saved ``result.json`` by its kind.

Reports format what a saved result holds; they never recompute the science.
"""

from eegctl.report.html import Report, Section
from eegctl.report.render import load_result, render_result

__all__ = ["Report", "Section", "load_result", "render_result"]

"""eegctl.report: one self-contained HTML report system for every command.

- :class:`eegctl.report.html.Report`: the page builder (summary, sections, tables, figures,
  CSV exports, configuration and provenance), written atomically.
- :mod:`eegctl.report.style`: one figure style (:func:`~eegctl.report.style.figure`,
  :data:`~eegctl.report.style.PALETTE`, :func:`~eegctl.report.style.kde_plot`).
- :mod:`eegctl.report.figures`: figures as embedded images (with the legibility rules: 100 dpi
  or more, no text below 8 pt), min/max decimation of long series, the progress callback
  (:func:`~eegctl.report.figures.progress_to`).
- :func:`eegctl.report.render.render_result`: re-render a saved ``result.json`` by its kind.
- :mod:`eegctl.report.identify_detail`: the identify report's per-channel parts, with the hook
  :data:`~eegctl.report.identify_detail.DETAIL_BLOCKS` for extra blocks in a detail section.

Reports format what a saved result holds; they never recompute the science.
"""

import lazy_loader as _lazy

# the names and their modules: __init__.pyi (loaded on first use, SPEC 1)
__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)

# The public names of eegctl.report and where each lives. __init__.py loads them lazily
# (lazy_loader.attach_stub reads this file); type checkers read it as the interface.
from .html import Report, Section
from .render import load_result, render_result

__all__ = ["Report", "Section", "load_result", "render_result"]

"""eegctl: stochastic models and closed-loop control of seizure EEG.

The public Python API. The CLI (``eegctl ...``) is a thin layer over these functions.

Names load lazily (scientific-python SPEC 1, with ``lazy_loader`` as MNE does): ``import
eegctl`` is fast and loads no scientific library; ``eegctl.run_identify`` (or ``from eegctl
import run_identify``) imports its module on first use. Each public name and the module it
comes from are listed once, in ``__init__.pyi``, which type checkers read as well.
"""

import lazy_loader as _lazy

from ._version import __version__ as __version__

__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)

"""Input and output: EDF recordings, seizure annotations, atomic result files.

The only layer that imports MNE (in :mod:`eegctl.io.edf`).
"""

import lazy_loader as _lazy

# the names and their modules: __init__.pyi (loaded on first use, SPEC 1)
__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)

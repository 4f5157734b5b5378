"""Imports that cost start-up time, made cheaper without changing what is computed (issue 24).

``import cma`` imports scipy.stats (for a Kendall tau that only cma's surrogate models use,
with a fallback of its own) and matplotlib.pyplot (for ``cma.plot``) at module level: some
2-4 s of CPU on the shared test machine, several times what a whole ``fatcosim tune`` of 400
evaluations spends in its runs. :func:`import_cma` imports cma with those two held back, so
that cma takes its own fallbacks for them; the CMA-ES itself (sampling, adaptation) uses
numpy only and gives the same numbers (tests/test_imports.py).
"""

from __future__ import annotations

import importlib.abc
import sys
import warnings

__all__ = ["import_cma", "HELD_BACK"]

#: The top-level packages :func:`import_cma` keeps cma from importing at its own import.
HELD_BACK = ("scipy", "matplotlib")


class _HoldBack(importlib.abc.MetaPathFinder):
    """A finder that refuses the :data:`HELD_BACK` packages (as if they were not installed)."""

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in HELD_BACK:
            raise ModuleNotFoundError(f"{name} held back while cma is imported", name=name)
        return None


def import_cma():
    """The ``cma`` module, imported without scipy and matplotlib unless they are imported already.

    Returns
    -------
    module
        ``cma``; its ``cma.plot`` is then unavailable in this process (fatcosim draws its own
        figures).
    """
    if "cma" in sys.modules:
        return sys.modules["cma"]
    finder = _HoldBack()
    sys.meta_path.insert(0, finder)
    try:
        with warnings.catch_warnings():  # cma warns that cma.plot is not available
            warnings.simplefilter("ignore")
            import cma
    finally:
        sys.meta_path.remove(finder)
    return cma

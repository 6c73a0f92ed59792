"""Import scipy without loading numpy's tool submodules (a start-up cost, never a result).

numpy ≥ 2 loads some submodules (``f2py``, ``testing``, ...) on first attribute access, and
scipy ≥ 1.15's bundled ``array_api_compat`` walks ``dir(numpy)`` with ``hasattr`` when scipy is
first imported (``scipy/_lib/array_api_compat/_internal.py:clone_module``). That imports
``numpy.f2py`` (its Fortran parser compiles ~150 regular expressions) and ``numpy.testing``
(``unittest``, ``email``, ``importlib.metadata``): measured with cProfile, 0.48 s of the 1.8 s
of imports of a warm ``optocell simulate`` on the loaded 2-core EPYC (issue 22), on the
critical path of every command that touches scipy. None of these is part of the array API
namespace that scipy clones, so :func:`prime_scipy` imports scipy's array-API layer once with
them left out of ``dir(numpy)`` and ``numpy.__all__``; ``numpy`` is restored at once
(``numpy.f2py`` etc. still import on first use; ``dir(numpy)`` and ``numpy.__all__`` are
unchanged afterwards).

Second, scipy ≥ 1.15 rewrites the docstring of every function it tags with
``xp_capabilities`` when the function's module is imported (a numpydoc parse and re-render per
function, ``scipy/_lib/_array_api.py``): ~30 % of ``import scipy.optimize, scipy.special``
(measured side by side, 4.4-5.0 s → 3.2-3.4 s on the loaded machine). :func:`prime_scipy`
replaces the parser that decorator uses by :class:`_AppendNote`, which appends the same
"Array API Standard Support" note to the docstring as text: the capabilities scipy records are
the same, only the note's place in ``help()`` differs (end of the docstring instead of its
Notes section). If scipy's layout differs from this, nothing is replaced. Only the command line
does this (:data:`LIGHT_DOCS`, set by ``optocell.cli.main``): a program that imports optocell as a
library keeps scipy's own docstring rendering.

Core modules that import scipy at module level call :func:`prime_scipy` first; those on the
warm path import ``scipy.sparse`` only where they use it, through :func:`sparse_module`. Since
scipy is then no longer imported when optocell's core is, importing this module installs a
finder (:func:`install`) that primes scipy whenever anything imports it first (a fit's
``scipy.optimize``, scikit-fem's ``scipy.sparse``): same modules, same result, once.
"""

from __future__ import annotations

import sys

#: replace scipy's docstring rewriting (set by the command line only; a library import keeps scipy as it is)
LIGHT_DOCS = False

#: numpy's lazily imported tool modules (not array-API functions) that scipy's clone would load
NUMPY_TOOLS = ("f2py", "testing", "ctypeslib", "matlib")


def prime_scipy() -> None:
    """Import ``scipy._lib._array_api`` (once) with :data:`NUMPY_TOOLS` hidden from ``dir(numpy)``."""
    if "scipy._lib._array_api" in sys.modules:
        return
    import numpy

    original = numpy.__dict__.get("__dir__")
    if original is None:  # a numpy without a module __dir__: nothing to hide
        import scipy._lib._array_api  # noqa: F401
        return
    hidden = {n for n in NUMPY_TOOLS if f"numpy.{n}" not in sys.modules}
    names = numpy.__dict__.get("__all__")
    numpy.__dir__ = lambda: [n for n in original() if n not in hidden]
    if names is not None:  # ``from numpy import *`` (the clone's first pass) reads __all__
        numpy.__all__ = [n for n in names if n not in hidden]
    try:
        import scipy._lib._array_api as api
    finally:
        numpy.__dir__ = original
        if names is not None:
            numpy.__all__ = names
    if LIGHT_DOCS:
        _light_capability_notes(api)


class _Hidden:
    """numpy's tool modules hidden from ``dir(numpy)`` and ``numpy.__all__`` inside the block."""

    def __enter__(self):
        import numpy

        self.np, self.original, self.names = numpy, numpy.__dict__.get("__dir__"), numpy.__dict__.get("__all__")
        if self.original is not None:
            hidden = {n for n in NUMPY_TOOLS if f"numpy.{n}" not in sys.modules}
            numpy.__dir__ = lambda: [n for n in self.original() if n not in hidden]
            if self.names is not None:
                numpy.__all__ = [n for n in self.names if n not in hidden]
        return self

    def __exit__(self, *exc):
        if self.original is not None:
            self.np.__dir__ = self.original
            if self.names is not None:
                self.np.__all__ = self.names
        return False


class _PrimingLoader:
    """Wraps scipy's own loader: the package and its array-API layer run inside :class:`_Hidden`."""

    def __init__(self, inner):
        self.inner = inner

    def create_module(self, spec):
        return self.inner.create_module(spec)

    def exec_module(self, module):
        with _Hidden():
            self.inner.exec_module(module)
            import scipy._lib._array_api as api
        if LIGHT_DOCS:
            _light_capability_notes(api)

    def __getattr__(self, name):  # get_resource_reader, is_package, ...
        return getattr(self.inner, name)


class _PrimingFinder:
    """On ``sys.meta_path`` until scipy is first imported (by anyone: optocell, scikit-fem, a fit's
    ``scipy.optimize``): then scipy is imported as :func:`prime_scipy` does, and the finder leaves."""

    def find_spec(self, name, path=None, target=None):
        if name != "scipy":
            return None
        uninstall()
        from importlib.machinery import PathFinder

        spec = PathFinder.find_spec(name, path)
        if spec is not None and spec.loader is not None and hasattr(spec.loader, "exec_module"):
            spec.loader = _PrimingLoader(spec.loader)
        return spec


_FINDER = _PrimingFinder()


def install() -> None:
    """Prime scipy whenever it is first imported (see :class:`_PrimingFinder`); done when
    :mod:`optocell.scipy_import` is imported, i.e. by every core module that may need scipy."""
    if "scipy" not in sys.modules and _FINDER not in sys.meta_path:
        sys.meta_path.insert(0, _FINDER)


def uninstall() -> None:
    while _FINDER in sys.meta_path:
        sys.meta_path.remove(_FINDER)


def sparse_module():
    """``scipy.sparse``, imported (through :func:`prime_scipy`) on first use: core modules call this
    inside the functions that need sparse matrices, so a warm command whose results come from the
    disk cache never imports scipy (0.2-0.3 s of a warm ``simulate``, issue 22.3)."""
    if "scipy.sparse" not in sys.modules:
        prime_scipy()
    import scipy.sparse

    return scipy.sparse


class _AppendNote:
    """Stands for numpydoc's ``FunctionDoc`` in scipy's ``xp_capabilities``: ``doc["Notes"]``
    collects the note, ``str()`` gives a signature line, then the docstring with the notes
    appended (the decorator drops the first line)."""

    def __init__(self, f):
        self._doc = getattr(f, "__doc__", None) or ""
        self._notes: list = []

    def __getitem__(self, section: str) -> list:
        return self._notes

    def __str__(self) -> str:
        notes = "\n".join(str(n) for n in self._notes)
        return "\n" + self._doc.rstrip() + (f"\n\n{notes}\n" if notes else "")


def _light_capability_notes(api) -> None:
    from scipy._lib import _docscrape

    if getattr(api, "FunctionDoc", None) is _docscrape.FunctionDoc and callable(getattr(api, "xp_capabilities", None)):
        api.FunctionDoc = _AppendNote
    # the same for scipy.linalg's batching note (``_apply_over_batch``: 70 numpydoc parses when
    # scipy.optimize imports scipy.linalg, ~0.1 s of a warm `fit`); the ``rng`` decorator of the
    # same module then keeps the function's own docstring instead of rewriting its rng entry
    from scipy._lib import _util as util

    if getattr(util, "FunctionDoc", None) is _docscrape.FunctionDoc \
            and callable(getattr(util, "_apply_over_batch", None)):
        util.FunctionDoc = _AppendNote


install()

__all__ = ["LIGHT_DOCS", "NUMPY_TOOLS", "install", "prime_scipy", "sparse_module", "uninstall"]

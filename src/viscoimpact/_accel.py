"""Optional compiled kernels: lazy numba with a plain-Python fallback.

numba is an optional extra (``pip install viscoimpact[fast]``).  This module
never imports it at import time; it is imported on the first call of a
decorated function (or of :func:`enabled` / :func:`active_path`).

API (small on purpose)
----------------------
``njit(**options)``
    Decorator for kernels.  ``@njit()`` (or bare ``@njit``) returns a lazy
    wrapper: on its first call, if numba is usable, every function decorated
    in the same module (and in the modules of the kernels it imports) is
    replaced *in the module's namespace* by
    ``numba.njit(cache=True, **options)(function)`` (so kernels may call each
    other, across modules too), and the call goes to the compiled version.
    Call kernels through the imported wrapper (``from m import f``; ``f(...)``):
    it honours ``VISCOIMPACT_NO_NUMBA`` at every call.  Without numba, or with
    ``VISCOIMPACT_NO_NUMBA=1``, the plain Python function is called (slow:
    callers should prefer their numpy path then, see :func:`enabled`).
    ``wrapper.py_func`` is the undecorated function.
``enabled(n=None, per_case=..., per_call=...)``
    Without ``n``: ``True`` when numba is installed and not disabled by the
    environment variable ``VISCOIMPACT_NO_NUMBA`` (any value but
    ``""``/``"0"``); numba is imported.  With ``n`` (the cases of a call) it
    is the dispatchers' question "kernel or numpy for this call?", answered
    without importing numba while the numpy path is cheaper: importing numba
    and loading a kernel's cache costs ~0.35 s on an idle machine (~1-4
    CPU-s under load), which a process solving one case (a CLI command, a
    scalar call) never earns back.  The numpy path's estimated cost of the
    call (``per_call + per_case n`` seconds) is added to an account; the
    kernels are used once numba is loaded, or once the account (this call
    included) reaches :data:`BUDGET` -- a ski-rental rule: a process never
    pays more than about twice the better of the two choices.  Set
    ``VISCOIMPACT_NUMBA=1`` to use the kernels for every call (the tests of
    the kernels, benchmarks); ``VISCOIMPACT_NO_NUMBA=1`` never.  The
    variables are read on every call (tests may set them at run time); the
    import of numba is attempted once.
``active_path()``
    ``"numba"`` or ``"numpy"``: which path the library's dispatchers take.
``numba_version()``
    The installed numba version, or ``None``.

The compiled code is cached on disk next to the sources (numba's ``cache=True``;
where that is not writable, numba's user-wide cache directory or
``NUMBA_CACHE_DIR``): the first call in a fresh environment compiles, later
processes load the cache.  numba keys each cache by its own source file:
a kernel that calls kernels of another module keeps its cached copy of them
when only that other module is edited -- after editing a kernel module,
touch the modules that import its kernels (or clear ``__pycache__``).
"""

from __future__ import annotations

import importlib.util
import os

__all__ = ["njit", "enabled", "active_path", "numba_version", "available", "BUDGET"]

_ENV = "VISCOIMPACT_NO_NUMBA"
_FORCE = "VISCOIMPACT_NUMBA"
_numba = None          # the module once imported
_tried = False         # import attempted
_found = None          # numba installed (find_spec, without importing it)
#: numpy-path seconds a process may spend before the kernels are loaded: the
#: cost of importing numba and loading a kernel's cache (0.35 s idle, measured
#: 1.9 + 2.1 s under load 8: docs/performance.md)
BUDGET = 0.5
_spent = 0.0           # estimated numpy-path seconds so far


def _import_numba():
    global _numba, _tried
    if not _tried:
        _tried = True
        try:
            import numba  # noqa: PLC0415 -- optional extra, imported lazily
        except Exception:  # ImportError, or a numba broken by its numpy
            numba = None
        _numba = numba
    return _numba


def _disabled():
    return os.environ.get(_ENV, "") not in ("", "0")


def available():
    """``True`` if numba is installed and not disabled -- without importing it."""
    global _found
    if _disabled():
        return False
    if _found is None:
        if _tried:
            _found = _numba is not None
        else:
            _found = importlib.util.find_spec("numba") is not None
    return _found


def enabled(n=None, per_case=1e-4, per_call=2e-3):
    """``True`` if compiled kernels are used (numba present, not disabled);
    with ``n``: for a call of ``n`` cases whose numpy path costs about
    ``per_call + per_case * n`` seconds (see the module docstring)."""
    global _spent
    if n is None or _numba is not None:
        return not _disabled() and _import_numba() is not None
    if not available():
        return False
    if os.environ.get(_FORCE, "") not in ("", "0"):
        return _import_numba() is not None
    cost = per_call + per_case * n
    if _spent + cost < BUDGET:
        _spent += cost
        return False
    return _import_numba() is not None


def active_path():
    """``"numba"`` or ``"numpy"``: the path taken by the library's dispatchers."""
    return "numba" if enabled() else "numpy"


def numba_version():
    """Version string of the installed numba, or ``None``."""
    nb = _import_numba()
    return None if nb is None else nb.__version__


class _Lazy:
    """A function compiled with numba on first call (see module docstring)."""

    def __init__(self, fn, options):
        self.py_func = fn
        self._options = options
        self._compiled = None
        self.__name__ = fn.__name__
        self.__qualname__ = fn.__qualname__
        self.__doc__ = fn.__doc__
        self.__module__ = fn.__module__
        self.__wrapped__ = fn

    def _compile_module(self):
        _compile_namespace(self.py_func.__globals__)
        if self._compiled is None:      # not reachable from its module's names
            self._compiled = _import_numba().njit(cache=True, **self._options)(self.py_func)

    def __call__(self, *args):
        if _disabled() or _import_numba() is None:
            return self.py_func(*args)
        if self._compiled is None:
            self._compile_module()
        return self._compiled(*args)

    def __repr__(self):
        return f"<viscoimpact._accel.njit {self.__qualname__}>"


_done_namespaces = set()


def _compile_namespace(ns):
    """Replace every :class:`_Lazy` in the module namespace ``ns`` by its
    numba dispatcher (compiled on its first call), and do the same for the
    modules those functions come from (kernels imported from another module
    call that module's kernels)."""
    if id(ns) in _done_namespaces:
        return
    _done_namespaces.add(id(ns))
    nb = _import_numba()
    homes = []
    for name, obj in list(ns.items()):
        if isinstance(obj, _Lazy):
            if obj._compiled is None:
                obj._compiled = nb.njit(cache=True, **obj._options)(obj.py_func)
            ns[name] = obj._compiled
            homes.append(obj.py_func.__globals__)
    for home in homes:
        _compile_namespace(home)


def njit(fn=None, **options):
    """Decorator: compile ``fn`` with numba on first use (``cache=True``),
    fall back to plain Python without numba.  ``options`` go to
    ``numba.njit`` (e.g. ``fastmath=False``, ``error_model="numpy"``;
    ``_nrt=False`` for a kernel that allocates no array: numba then emits no
    reference counting for its array arguments and views, whose atomic
    operations were a quarter of the event search's time)."""
    if fn is None:
        return lambda f: _Lazy(f, options)
    return _Lazy(fn, options)

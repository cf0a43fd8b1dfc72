"""Optional ahead-of-use compilation of the numerical kernels with numba.

The kernels are plain Python. When numba is importable (it is in ``requirements.txt``) they
are compiled on first use and cached; set ``HYDRAULIC_SIM_NO_JIT=1`` to run them as Python.
The tests check that both paths give the same numbers.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar, cast

F = TypeVar('F', bound=Callable[..., Any])

try:  # pragma: no cover - exercised by the environment, not by logic
    if os.environ.get('HYDRAULIC_SIM_NO_JIT', '') == '1':
        raise ImportError('disabled by HYDRAULIC_SIM_NO_JIT')
    import numba

    JIT_ENABLED = True
except ImportError:  # pragma: no cover
    numba = None
    JIT_ENABLED = False


def jit(func: F) -> F:
    """Compile ``func`` in nopython mode when numba is available, else return it as is.

    Typed as the identity: a compiled kernel is called exactly as the Python function
    (numba ships no type information, so the dispatcher it returns is cast to ``F``).
    """
    if numba is None:
        return func
    return cast(F, numba.njit(cache=True, fastmath=False)(func))


def python_version(func: F) -> F:
    """The uncompiled Python function behind a kernel (itself when numba is absent)."""
    return cast(F, getattr(func, 'py_func', func))

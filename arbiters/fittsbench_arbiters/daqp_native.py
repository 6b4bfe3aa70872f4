"""DAQP's C entry point called from compiled code: the QP arbiter's solves at the solver's cost.

``daqp.solve`` (DAQP's own Python API, a Cython function) costs about 3.6 us a call on the QP
arbiter's 7-variable problems, of which DAQP's setup and solve are about 0.8 us: the rest is
argument parsing, buffer checks and the result's objects. This module calls the same C
function the Cython one calls, ``daqp_quadprog(result, problem, settings)``, from a compiled
loop over a batch's slots (about 1 us a call), on the same arrays and with the same settings
(``daqp_default_settings``, which fills exactly the Cython function's defaults), so the
solutions are the same bit for bit.

The C structs' layouts (``DAQPProblem`` 80 bytes, ``DAQPResult`` 64 bytes on 64-bit
platforms) are those of the DAQP versions in :data:`CHECKED`; for any other version, on a
platform without 64-bit pointers, or if the self-check (one problem through both calls,
compared bit for bit) fails, :func:`entry` returns ``None`` and the arbiter calls
``daqp.solve`` as before.
"""

from __future__ import annotations

import ctypes
import functools
import sys
from collections.abc import Callable
from ctypes import c_int, c_uint64
from typing import Any

import daqp
import numpy as np
from numba import njit

#: DAQP releases whose ``types.h`` and ``api.h`` this module's layouts were checked against.
CHECKED = ("0.11.",)

_PROBLEM = 10  # DAQPProblem in 64-bit words: n, m, ms (+ pad); H, f, A, bupper, blower, sense;
# break_points; nh, problem_type
_RESULT = 8  # DAQPResult: x, lam; fval, soft_slack; exitflag, iter, nodes (+ pad); 2 times
_EXITFLAG = 8  # DAQPResult.exitflag, in 32-bit words
_ITER_LIMIT = 11  # DAQPSettings.iter_limit, in 32-bit words
_SETTINGS = 64  # DAQPSettings is 136 bytes in 0.11; 512 reserved


def _version() -> str:
    from importlib.metadata import version

    return version("daqp")


@functools.cache
def entry() -> Callable[..., None] | None:
    """``daqp_quadprog`` as a ctypes function of three addresses, or ``None`` where it cannot
    be called safely (see the module's docstring). Looked up once per process."""
    try:
        if sys.maxsize <= 2**32 or not _version().startswith(CHECKED):
            return None
        lib = ctypes.CDLL(daqp.__file__)
        fn = lib.daqp_quadprog
        fn.argtypes = [c_uint64, c_uint64, c_uint64]
        fn.restype = None
        defaults = lib.daqp_default_settings
        defaults.argtypes = [c_uint64]
        defaults.restype = None
        _SETTINGS_BUF[:] = 0
        defaults(_SETTINGS_BUF.ctypes.data)
        return fn if _self_check(fn) else None
    except Exception:  # no such symbol, no metadata, ...: the Python API then
        return None


#: The settings every native call uses: DAQP's defaults (filled by ``entry``).
_SETTINGS_BUF = np.zeros(_SETTINGS, dtype=np.int64)


def _self_check(fn: Callable[..., None]) -> bool:
    """One problem with an active bound and an equality row, through ``daqp.solve`` and
    through ``fn``: the same solution bit for bit, and the same exit flag."""
    n = 3
    P = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]])
    f = np.array([-8.0, 1.0, 0.5])
    A = np.array([[1.0, 1.0, 1.0]])
    bupper = np.array([0.5, 0.5, 0.5, 0.2])
    blower = np.array([-0.5, -0.5, -0.5, -1e30])
    sense = np.zeros(n + 1, dtype=c_int)
    sense[n] = 5
    x_ref, _, flag_ref, _ = daqp.solve(P, f, A, bupper, blower, sense)
    rows = NativeRows(fn, P[None], f[None], A[None], bupper[None], blower[None], sense)
    v = np.zeros((1, n))
    count = np.zeros(1, dtype=np.int64)
    rows.solve(np.zeros(1, dtype=np.int64), v, count)
    flag = int(rows.flags[0, _EXITFLAG])
    return flag == flag_ref and rows.ok(0) and v[0].tobytes() == np.asarray(x_ref).tobytes()


class NativeRows:
    """DAQP problems over the rows of a batch's arrays, one per slot, solved by compiled
    calls of ``daqp_quadprog``: slot ``s``'s problem is ``P[s]``, ``f[s]``, ``A[s]`` (no rows:
    ``A`` is ``None``), ``bupper[s]``, ``blower[s]`` and ``sense`` (shared), with the first
    ``n`` constraints simple bounds, as ``daqp.solve`` reads them. The structs point into
    these arrays, which this object keeps alive; they must not be reallocated.

    Args:
        fn: :func:`entry`'s function.
        P: (B, n, n) the cost matrices.
        f: (B, n) the linear terms (rows may be views, e.g. ``terms[:, 0]``).
        A: (B, k, n) the general rows (k = 0 or 1), or ``None``.
        bupper, blower: (B, m) the bounds, simple first.
        sense: (m,) ``intc`` constraint types.
    """

    def __init__(
        self,
        fn: Callable[..., None],
        P: np.ndarray,
        f: np.ndarray,
        A: np.ndarray | None,
        bupper: np.ndarray,
        blower: np.ndarray,
        sense: np.ndarray,
    ) -> None:
        B, n = f.shape
        m = bupper.shape[1]
        k = 0 if A is None else A.shape[1]
        for name, a in (("P", P), ("bupper", bupper), ("blower", blower), ("sense", sense)):
            if not a.flags.c_contiguous:
                raise ValueError(f"{name} must be C-contiguous")
        if f.strides[1] != 8 or (A is not None and not A.flags.c_contiguous):
            raise ValueError("f's rows and A must be contiguous")
        if sense.dtype != np.intc or sense.shape != (m,):
            raise ValueError(f"sense must be ({m},) intc")
        self.fn = fn
        self._keep = (P, f, A, bupper, blower, sense)
        self.x = np.zeros((B, n))
        self.lam = np.zeros((B, m))
        self.prob = np.zeros((B, _PROBLEM), dtype=np.int64)
        self.res = np.zeros((B, _RESULT), dtype=np.int64)
        self.flags = self.res.view(np.int32)  # (B, 2 * _RESULT): the exit flags at _EXITFLAG
        ints = self.prob.view(np.int32)
        for s in range(B):
            ints[s, 0:3] = (n, m, m - k)
            self.prob[s, 2:8] = (
                P[s].ctypes.data,
                f[s].ctypes.data,
                0 if k == 0 or A is None else A[s].ctypes.data,
                bupper[s].ctypes.data,
                blower[s].ctypes.data,
                sense.ctypes.data,
            )
            self.res[s, 0] = self.x[s].ctypes.data
            self.res[s, 1] = self.lam[s].ctypes.data
        #: The addresses of the problem structs, the result structs and the settings.
        self.addr = (self.prob.ctypes.data, self.res.ctypes.data, _SETTINGS_BUF.ctypes.data)

    def ok(self, slot: int) -> bool:
        """Whether slot ``slot``'s last solve ended with a positive exit flag."""
        return bool(self.flags[slot, _EXITFLAG] > 0)

    def solve(self, slots: np.ndarray, v: np.ndarray, count: np.ndarray) -> None:
        """Solve the problems of ``slots`` (int64): ``v[s]`` takes slot ``s``'s solution where
        DAQP's exit flag is positive, nan elsewhere (as the arbiter reads ``daqp.solve``), and
        ``count[s]`` counts the call."""
        prob, res, settings = self.addr
        solve_rows(self.fn, slots, prob, res, settings, self.flags, self.x, v, count)


@njit(cache=True, fastmath=False)
def solve_slot(
    fn: Any,
    s: int,
    prob: int,
    res: int,
    settings: int,
    flags: np.ndarray,
    x: np.ndarray,
    v: np.ndarray,
    count: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """``daqp_quadprog`` for slot ``s`` (its structs at ``prob`` and ``res``, rows of
    ``_PROBLEM`` and ``_RESULT`` words; ``flags`` is the result structs' array as 32-bit
    words), the solution into ``v[s]`` (nan where the exit flag is not positive)."""
    fn(np.uint64(res + s * _RESULT * 8), np.uint64(prob + s * _PROBLEM * 8), np.uint64(settings))
    count[s] += 1
    n = x.shape[1]
    if flags[s, _EXITFLAG] > 0:
        for c in range(n):
            v[s, c] = x[s, c]
    else:
        for c in range(n):
            v[s, c] = np.nan


@njit(cache=True, fastmath=False)
def solve_rows(
    fn: Any,
    slots: np.ndarray,
    prob: int,
    res: int,
    settings: int,
    flags: np.ndarray,
    x: np.ndarray,
    v: np.ndarray,
    count: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:func:`solve_slot` for the slots ``slots``."""
    for k in range(slots.shape[0]):
        solve_slot(fn, slots[k], prob, res, settings, flags, x, v, count)

"""A kinematics' TCP placement read in compiled code where it lives, instead of copied out.

Pinocchio's ``SE3.translation`` and ``.rotation`` are views of the placement's memory (the
frame placement a Jacobian's call updates, ``data.oMf[frame]``). A lock-step batch that asks
Pinocchio for every slot's Jacobian can then read every slot's placement in its compiled
kernel, at the addresses of those views (:func:`placement_addresses`, :func:`placement`),
with no per-slot copy in Python. Where they are not views (another Pinocchio build), the
placement is to be copied into arrays of the batch's own and read there: :class:`Placements`
hides the difference.

Depends on NumPy and numba only (numba for :mod:`.linalg` too).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import carray, farray, njit, types
from numba.extending import intrinsic

__all__ = ["Placements", "placement", "placement_addresses", "poses_into"]


@intrinsic
def _pointer(typingctx, address):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """An int64 address as a pointer to float64 (for ``numba.carray``)."""
    sig = types.CPointer(types.float64)(types.int64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.float64)))

    return sig, codegen


@njit(cache=True, fastmath=False)
def placement(places: np.ndarray, s: int) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
    """Row ``s``'s position (3,) and rotation (3, 3) at the addresses ``places[s]`` (the
    rotation column-major, as Eigen stores it)."""
    t = carray(_pointer(places[s, 0]), (3,))  # type: ignore[call-arg]
    return t, farray(_pointer(places[s, 1]), (3, 3))  # type: ignore[call-arg]


@njit(cache=True, fastmath=False)
def poses_into(slots: np.ndarray, places: np.ndarray, pose: np.ndarray) -> None:  # pragma: no cover
    """The placements of ``slots`` (:func:`placement`) as 4 x 4 homogeneous rows of ``pose``
    (``SE3.homogeneous``'s values)."""
    for k in range(slots.shape[0]):
        s = slots[k]
        t, R = placement(places, s)
        P = pose[s]
        for r in range(3):
            for c in range(3):
                P[r, c] = R[r, c]
            P[r, 3] = t[r]
            P[3, r] = 0.0
        P[3, 3] = 1.0


def placement_addresses(M: Any) -> tuple[int, int] | None:
    """The addresses of a Pinocchio ``SE3``'s translation and rotation where they are views of
    its memory laid out as :func:`placement` reads them (checked by writing through ``M`` and
    reading the views; ``M`` is left as it was), else None."""
    t, R = M.translation, M.rotation
    if not (isinstance(t, np.ndarray) and isinstance(R, np.ndarray)):
        return None
    if t.flags.owndata or R.flags.owndata or not R.flags.f_contiguous or t.shape != (3,):
        return None
    saved = M.copy()
    try:
        M.translation = np.array([1.0, 2.0, 3.0])
        M.rotation = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        live = t[1] == 2.0 and R[0, 1] == -1.0 and R[1, 0] == 1.0
    finally:
        M.translation = saved.translation
        M.rotation = saved.rotation
    return (int(t.ctypes.data), int(R.ctypes.data)) if live else None


class Placements:
    """Where compiled code reads the placements of ``n`` rows (one Pinocchio ``SE3`` a row,
    live: each follows its data): ``places`` (n, 2) int64, the addresses :func:`placement`
    reads.

    A row set to a placement whose translation and rotation are views
    (:func:`placement_addresses`) reads that memory, and :meth:`copy` does nothing for it;
    for any other, the addresses are rows of arrays of this object's, which :meth:`copy` fills
    from the placement (call it after each update of the placement).
    """

    def __init__(self, n: int) -> None:
        self.places = np.zeros((n, 2), dtype=np.int64)
        self._Ms: list[Any] = [None] * n  # kept: a row's addresses are its placement's memory
        self._copied = np.zeros(n, dtype=np.bool_)
        #: Some row reads copies (:meth:`copy` is then to be called after each update).
        self.copies = False
        self._t, self._R = np.zeros((n, 3)), np.zeros((n, 3, 3))

    def set(self, s: int, M: Any) -> None:
        """Row ``s`` reads the placement ``M``."""
        found = placement_addresses(M)
        self._Ms[s] = M
        if found is not None:
            self.places[s] = found
            self._copied[s] = False
        else:
            self.places[s] = self._t[s].ctypes.data, self._R[s].ctypes.data
            self._copied[s] = True
            self.copies = True

    def copy(self, s: int) -> None:
        """Row ``s``'s placement into this object's arrays, where its addresses are theirs (the
        rotation transposed: its memory then column-major, as Eigen's)."""
        if self._copied[s]:
            M = self._Ms[s]
            self._t[s] = M.translation
            self._R[s] = M.rotation.T

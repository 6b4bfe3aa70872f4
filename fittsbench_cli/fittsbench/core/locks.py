"""One writer per output folder: an advisory lock file inside it, held while a command writes.

A command that writes a folder (``run``, ``score``, ``compare --out``, ``baseline``,
``validate``, and their Python functions) holds ``FOLDER/.fittsbench.lock`` locked
(``flock``) from before it looks at the folder until it is done; a second writer of the same
folder is refused at once, naming the first one's process, instead of racing it. The kernel
drops the lock when its process dies, so a killed writer never leaves the folder locked (the
empty lock file it may leave is ignored). ``--force`` takes the lock of the folder it moves
aside, so a folder being written is never moved away under its writer.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from fittsbench.core.errors import ResultsError, os_problem

#: The lock file's name (ignored wherever a folder's content is judged).
LOCK_NAME = ".fittsbench.lock"

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock, as before
    fcntl = None  # type: ignore[assignment]


#: The lock descriptors this process holds. A forked child (a pool's worker) closes its
#: copies at once: a lock lives as long as any copy of its descriptor, so a worker outliving a
#: killed writer would otherwise keep the folder locked.
_HELD: set[int] = set()


def _close_inherited() -> None:
    for fd in list(_HELD):
        try:
            os.close(fd)
        except OSError:
            pass
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_inherited)


def _holder(lock: Path) -> str:
    try:
        text = lock.read_text(encoding="ascii", errors="replace").strip()
    except OSError:
        return ""
    return f" (process {text})" if text.isdigit() else ""


def acquire(folder: Path, option: str = "--out") -> int | None:
    """Lock ``folder`` (an existing folder) for this process; return the lock's descriptor,
    or ``None`` when the folder is gone (moved or removed meanwhile).

    Raises:
        ResultsError: another process holds the lock (exit 2).
    """
    if fcntl is None:  # pragma: no cover
        return -1
    lock = folder / LOCK_NAME
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except FileNotFoundError:
            return None
        except OSError as exc:
            raise os_problem(exc, f"{option}: cannot lock {folder}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise ResultsError(
                f"{option}: {folder} is being written by another fittsbench{_holder(lock)}; "
                f"wait for it to end, or choose another {option}"
            ) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, str(os.getpid()).encode())
            _HELD.add(fd)
            return fd
        os.close(fd)  # the file was removed by the writer that just released it: again


def release(folder: Path, fd: int | None) -> None:
    """Remove the lock file and drop the lock (the file first: a writer waiting on this
    file's lock finds it gone and takes a new one)."""
    if fd is None or fd < 0 or fd not in _HELD:  # not held here (a forked child's copy)
        return
    _HELD.discard(fd)
    try:
        (folder / LOCK_NAME).unlink(missing_ok=True)
    except OSError:
        pass
    os.close(fd)


@contextmanager
def folder_lock(folder: Path, option: str = "--out") -> Iterator[None]:
    """Hold ``folder``'s lock inside this block, creating the folder (removed again on the way
    out if it was created here and is still empty).

    Raises:
        ResultsError: another process is writing the folder.
    """
    created = not folder.exists()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ResultsError(f"{option}: {folder} is a file, not a folder") from None
    except OSError as exc:
        raise os_problem(exc, f"{option}: cannot create {folder}") from None
    fd = acquire(folder, option)
    if fd is None:
        raise ResultsError(f"{option}: {folder} was removed while it was being prepared")
    try:
        yield
    finally:
        release(folder, fd)
        if created:
            try:
                folder.rmdir()
            except OSError:
                pass  # not empty: the command wrote into it

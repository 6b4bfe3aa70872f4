"""Atomic writers of every file fittsbench leaves in a result folder (text, JSON, CSV, parquet).

Every file is written to a temporary file in the destination folder and then moved into place
with :func:`os.replace`, so a reader never sees a half-written ``coefficients.json`` even when a
run is interrupted. The file gets the mode an ordinary ``open`` would give it (``0o666`` less
the process's umask), not the private ``0o600`` of a temporary file, so a group that shares a
result folder can read it.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd

from fittsbench.core import interrupt
from fittsbench.core.errors import os_problem

#: Temporary files being written now (removed if the process must exit at once).
_LIVE_TEMPS: set[Path] = set()


def remove_live_temps() -> None:
    """Remove the temporary files of writes in progress (before an immediate exit)."""
    for tmp in list(_LIVE_TEMPS):
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass


interrupt.add_permanent_hook(remove_live_temps)

#: Marks the temporary names made by :func:`atomic_path` (``.NAME.<random>.fbtmp<suffix>``).
TEMP_MARK = ".fbtmp"


def stale_temps(folder: Path) -> list[Path]:
    """Temporary files a killed process left in ``folder`` (not recursive)."""
    if not folder.is_dir():
        return []
    return sorted(
        p
        for p in folder.iterdir()
        if p.name.startswith(".") and TEMP_MARK in p.name and p.is_file()
    )


def current_umask() -> int:
    """The process's umask, read without changing it where the system says it (Linux's
    ``/proc/self/status``), else by setting and restoring it."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: Path, suffix: str) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` on success."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=f"{TEMP_MARK}{suffix}", dir=path.parent
    )
    try:
        if hasattr(os, "fchmod"):  # mkstemp's 0o600 would hide the file from the group
            os.fchmod(fd, 0o666 & ~current_umask())
    finally:
        os.close(fd)
    tmp = Path(tmp_name)
    _LIVE_TEMPS.add(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        _LIVE_TEMPS.discard(tmp)


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically and return ``path``."""
    try:
        with atomic_path(path, ".tmp") as tmp:
            tmp.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise os_problem(exc, f"cannot write {path}") from None
    return path


def write_with_atomic(path: Path, writer: Callable[[IO[bytes]], None]) -> Path:
    """Call ``writer`` on a binary file object that atomically becomes ``path``."""
    try:
        with atomic_path(path, path.suffix or ".tmp") as tmp, tmp.open("wb") as handle:
            writer(handle)
    except OSError as exc:
        raise os_problem(exc, f"cannot write {path}") from None
    return path


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars, NaN and containers to plain JSON values (NaN -> ``null``)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [to_jsonable(v) for v in value.tolist()]
    if isinstance(value, np.bool_ | bool):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating | float):
        number = float(value)
        return None if not math.isfinite(number) else number
    return value


def write_json_atomic(path: Path, payload: Any) -> Path:
    """Write ``payload`` as indented JSON (NaN and infinities as ``null``) atomically."""
    text = json.dumps(to_jsonable(payload), indent=2, sort_keys=False, allow_nan=False)
    return write_text_atomic(path, text + "\n")


def write_csv_atomic(path: Path, table: pd.DataFrame) -> Path:
    """Write ``table`` as CSV without the index, atomically."""
    return write_text_atomic(path, table.to_csv(index=False, lineterminator="\n"))


def write_parquet_atomic(path: Path, table: Any) -> Path:
    """Write a pyarrow table as parquet atomically."""
    import pyarrow.parquet as pq

    try:
        with atomic_path(path, ".tmp") as tmp:
            pq.write_table(table, tmp)
    except OSError as exc:
        raise os_problem(exc, f"cannot write {path}") from None
    return path

"""Output paths: a command writes only into a new or empty folder, or into its own kind of output.

Every command that writes names its kind of output (a run, a scoring, a baseline, a validation,
a population file, an image). An existing folder holding another kind of output (``score RUN_A
--out RUN_B`` where RUN_B is a run), or anything that is not fittsbench's, is refused; with
``--force`` the old content is moved aside, renamed with a time stamp, never deleted.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import datetime
from pathlib import Path

from fittsbench.core.errors import ResultsError, os_problem, shorten
from fittsbench.core.locks import LOCK_NAME, acquire, folder_lock, release

#: Kinds of output folder, and the files that make a folder one of them.
RUN, SCORE, BASELINE, VALIDATION, COMPARISON = (
    "run",
    "score",
    "baseline",
    "validation",
    "comparison",
)
_KIND_NAMES = {
    RUN: "a run folder (fittsbench run)",
    SCORE: "a scoring folder (fittsbench score)",
    BASELINE: "a baseline folder (fittsbench baseline)",
    VALIDATION: "a validation folder (fittsbench validate)",
    COMPARISON: "a comparison folder (fittsbench compare --out)",
}
#: A name longer than this cannot be created on common file systems.
NAME_MAX = 255


def folder_kind(path: Path) -> str | None:
    """The kind of fittsbench output ``path`` holds: one of the kinds above, ``None`` for a
    missing or empty folder, ``"other"`` for anything else (a file, a folder of other files)."""
    if not path.exists():
        return None
    if not path.is_dir():
        return "file"
    try:
        names = {p.name for p in path.iterdir()} - {LOCK_NAME}
    except OSError as exc:
        raise os_problem(exc, f"cannot read {path}") from None
    if not names:
        return None
    if "manifest.json" in names:
        if names & {"parts", "reaches.parquet", "trials.parquet", "trials.csv"}:
            return RUN
        return BASELINE
    if names & {"validation.json", "validation_seeds.json", "protocol.json"}:
        return VALIDATION
    if names & {"verdict.json", "data_comparison.json"}:
        return COMPARISON
    if "coefficients.json" in names or "report.md" in names:
        return SCORE
    return "other"


def describe(kind: str | None) -> str:
    if kind in _KIND_NAMES:
        return _KIND_NAMES[kind]
    if kind == "file":
        return "a file, not a folder"
    return "a folder of other files"


def check_name(path: Path, option: str = "--out") -> None:
    """Refuse a path that cannot be created: a part longer than the file system allows, or a
    file where a folder is needed."""
    for part in path.parts:
        if len(os.fsencode(part)) > NAME_MAX:
            raise ResultsError(
                f"{option}: the name {shorten(part, 60)!r} is {len(os.fsencode(part))} bytes "
                f"long; valid: at most {NAME_MAX}"
            )
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ResultsError(f"{option}: {parent} is a file, not a folder")
            break


def move_aside(path: Path) -> Path | None:
    """Rename ``path`` to ``NAME.replaced-YYYYmmdd-HHMMSS[-k]`` beside it (the suffix of a
    file kept last) and return the new path (``None``: another writer moved it first).
    Nothing is deleted; a folder is moved only while this process holds its lock (a folder
    another fittsbench is writing is refused)."""
    if path.is_dir():
        fd = acquire(path, "--force")
        if fd is None:
            return None
        try:
            moved = _rename_aside(path)
        except BaseException:
            release(path, fd)
            raise
        release(moved, fd)
        return moved
    return _rename_aside(path)


def _rename_aside(path: Path) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    stem, suffix = (path.name, "") if path.is_dir() else (path.stem, path.suffix)
    for k in range(1000):
        tag = f".replaced-{stamp}" + (f"-{k}" if k else "")
        target = path.with_name(f"{stem}{tag}{suffix}")
        if not target.exists():
            break
    try:
        path.rename(target)
    except OSError as exc:
        raise os_problem(exc, f"--force: cannot move {path} aside") from None
    return target


@contextmanager
def claim_folder(
    path: Path,
    kind: str,
    *,
    force: bool = False,
    inputs: tuple[Path, ...] = (),
    option: str = "--out",
) -> Iterator[Path | None]:
    """:func:`prepare_folder`, then ``path`` locked for this writer inside the block (see
    :mod:`fittsbench.core.locks`); yields where the old content was moved (``None``: nowhere).

    Raises:
        ResultsError: a refused folder, or one another fittsbench is writing (exit 2).
    """
    moved = prepare_folder(path, kind, force=force, inputs=inputs, option=option)
    with folder_lock(path, option):
        prepare_folder(path, kind, option=option)  # filled by another writer meanwhile?
        yield moved


def _within(inner: Path, outer: Path) -> bool:
    try:
        inner.resolve().relative_to(outer.resolve())
    except (ValueError, OSError):
        return False
    return True


def prepare_folder(
    path: Path,
    kind: str,
    *,
    force: bool = False,
    inputs: tuple[Path, ...] = (),
    option: str = "--out",
    hint: str = "",
) -> Path | None:
    """Check that a command making a ``kind`` folder may write into ``path``.

    A missing or empty folder is fine, and so is one of the same kind (it is updated), except a
    run folder (a run never writes into another run; ``--resume`` continues one). Anything else
    is refused, unless ``force``: then the old folder is moved aside and its new name returned.
    Nothing is created here (a command that fails later leaves nothing behind).

    Raises:
        ResultsError: a refused folder (exit 2), naming what it holds and the way out.
    """
    check_name(path, option)
    for source in inputs:
        if source.exists() and path.exists() and (_within(source, path) or _within(path, source)):
            raise ResultsError(
                f"{option}: {path} is (or holds) the input {source}; write somewhere else"
            )
    existing = folder_kind(path)
    if existing is None or (existing == kind and kind != RUN):
        return None
    if existing == "file" and not force:
        raise ResultsError(f"{option}: {path} is a file, not a folder")
    if not force:
        raise ResultsError(
            f"{option}: {path} is {describe(existing)}; a {kind} would overwrite it. Choose "
            f"another {option}{hint}, or give --force to move the old one aside (it is renamed, "
            "never deleted)"
        )
    return move_aside(path)


def prepare_file(
    path: Path,
    suffixes: tuple[str, ...],
    *,
    force: bool = False,
    same_kind: bool = True,
    option: str = "--out",
    move: bool = True,
) -> Path | None:
    """Check that a command writing one file (an image, a population) may write ``path``.

    A new file is fine; an existing file is replaced only when it is of the same kind
    (``same_kind``, e.g. a population file for ``calibrate``) and does not belong to a result
    folder (a run's own plots and tables are never replaced). Otherwise it is refused, or with
    ``force`` moved aside (``move=False``: only checked, nothing moved).

    Raises:
        ResultsError: a refused path (exit 2).
    """
    check_name(path, option)
    if path.suffix.lower() not in suffixes:
        return None  # the command names the valid suffixes itself
    if not path.exists():
        return None
    if path.is_dir():
        raise ResultsError(
            f"{option}: {path} is a folder; give a file name ending in {suffixes[0]}"
        )
    owner = next((p for p in list(path.parents)[:2] if folder_kind(p) in _KIND_NAMES), None)
    if same_kind and owner is None:
        return None
    if not force:
        why = (
            f"it belongs to {describe(folder_kind(owner))} {owner}"
            if owner is not None
            else "it is not a file this command writes"
        )
        raise ResultsError(
            f"{option}: {path} exists and {why}; choose another name, or give --force to move it "
            "aside (it is renamed, never deleted)"
        )
    return move_aside(path) if move else None


def is_population_file(path: Path) -> bool:
    """Whether ``path`` is a population YAML of ``fittsbench calibrate`` (``model`` and a
    ``parameters`` mapping), the one kind of file ``calibrate --out`` replaces."""
    try:
        if not path.is_file() or path.stat().st_size > 1_000_000:
            return False
        from fittsbench.core.yamlsafe import load_yaml

        data = load_yaml(path.read_text(encoding="utf-8"), str(path))
    except Exception:  # noqa: BLE001 - anything unreadable is not a population file
        return False
    return isinstance(data, dict) and "model" in data and isinstance(data.get("parameters"), dict)

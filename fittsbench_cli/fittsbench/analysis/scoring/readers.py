"""Read a table file of any common form, and say how it was read.

* CSV (also ``.tsv``/``.txt``): the delimiter (``,`` ``;`` tab ``|``) and the decimal mark
  (``.`` or ``,``) are detected from the file's first lines, the encoding is UTF-8 (with or
  without a byte-order mark) or else Latin-1;
* Excel ``.xlsx``/``.xlsm`` (the first sheet, through openpyxl);
* parquet.

Every reader returns the table and a :class:`ReadFormat`; the report states it, with the file's
sha256 (:func:`data_sha256`), so that a reader of the report can tell which file, read how,
gave the numbers.
"""

from __future__ import annotations

import csv
import hashlib
import io
import re
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from fittsbench.core.errors import DataError

#: Delimiters tried, in order of preference on a tie.
DELIMITERS = (",", ";", "\t", "|")
DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab", "|": "vertical bar"}
EXCEL_SUFFIXES = (".xlsx", ".xlsm")
PARQUET_SUFFIXES = (".parquet", ".pq")

_COMMA_DECIMAL = re.compile(r"^[+-]?\d+,\d+(?:[eE][+-]?\d+)?$")
_DOT_DECIMAL = re.compile(r"^[+-]?(?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?$")


@dataclass(frozen=True)
class ReadFormat:
    """How a file was read.

    Attributes:
        kind: ``"csv"``, ``"excel"`` or ``"parquet"``.
        delimiter: CSV column delimiter (``""`` for the others).
        decimal: CSV decimal mark (``""`` for the others).
        encoding: CSV text encoding.
        sheet: Excel sheet read.
    """

    kind: str
    delimiter: str = ""
    decimal: str = ""
    encoding: str = ""
    sheet: str = ""

    @property
    def text(self) -> str:
        """One phrase for the report."""
        if self.kind == "csv":
            name = DELIMITER_NAMES.get(self.delimiter, repr(self.delimiter))
            return (
                f"CSV, delimiter {name} ({self.delimiter!r}), decimal mark {self.decimal!r}, "
                f"encoding {self.encoding} (detected)"
            )
        if self.kind == "excel":
            return f"Excel workbook, sheet {self.sheet!r}"
        return "parquet"

    def as_dict(self) -> dict[str, str]:
        """JSON form."""
        return {
            "kind": self.kind,
            "delimiter": self.delimiter,
            "decimal": self.decimal,
            "encoding": self.encoding,
            "sheet": self.sheet,
        }


def data_sha256(path: Path | str) -> str:
    """sha256 of a data file, or of a folder's files (relative names and contents, sorted)."""
    path = Path(path)
    h = hashlib.sha256()
    if path.is_dir():
        for f in sorted(p for p in path.rglob("*") if p.is_file()):
            h.update(f.relative_to(path).as_posix().encode())
            h.update(hashlib.sha256(f.read_bytes()).digest())
    else:
        h.update(path.read_bytes())
    return h.hexdigest()


def _decode(raw: bytes) -> tuple[str, str]:
    try:
        return raw.decode("utf-8-sig"), "utf-8"
    except UnicodeDecodeError:
        return raw.decode("latin-1"), "latin-1"


def sniff_csv(text: str) -> tuple[str, str]:
    """``(delimiter, decimal mark)`` of CSV text, from its first lines.

    The delimiter is the candidate that splits the most lines into the same number (> 1) of
    fields, and among those the most fields; the decimal mark is ``,`` where the delimiter is
    not a comma and numbers written with a decimal comma outnumber those with a point.
    """
    lines = [line for line in text.splitlines()[:50] if line.strip()]
    best, best_score = ",", (0.0, 0)
    for delim in DELIMITERS:
        try:
            rows = list(csv.reader(lines, delimiter=delim))
        except csv.Error:
            continue
        counts = [len(r) for r in rows]
        if not counts:
            continue
        mode = max(set(counts), key=lambda c: (counts.count(c), c))
        if mode < 2:
            continue
        score = (counts.count(mode) / len(counts), mode)
        if score > best_score:
            best, best_score = delim, score
    decimal = "."
    if best != ",":
        try:
            rows = list(csv.reader(lines[1:], delimiter=best))
        except csv.Error:
            rows = []
        cells = [c.strip() for r in rows for c in r]
        n_comma = sum(1 for c in cells if _COMMA_DECIMAL.match(c))
        n_dot = sum(1 for c in cells if _DOT_DECIMAL.match(c))
        if n_comma and n_comma >= n_dot:
            decimal = ","
    return best, decimal


def read_table_file(path: Path) -> tuple[pd.DataFrame, ReadFormat]:
    """Read one table file (CSV of any delimiter and decimal mark, Excel, parquet).

    Raises:
        DataError: the file is missing or cannot be read as a table (the file is named).
    """
    suffix = path.suffix.lower()
    try:
        if suffix in PARQUET_SUFFIXES:
            return pd.read_parquet(path), ReadFormat("parquet")
        if suffix in EXCEL_SUFFIXES:
            return _read_excel(path)
        if suffix == ".xls":
            raise DataError(
                f"{path}: the old Excel format .xls is not read; save the sheet as .xlsx or CSV"
            )
        raw = path.read_bytes()
        text, encoding = _decode(raw)
        delimiter, decimal = sniff_csv(text)
        table = pd.read_csv(io.StringIO(text), sep=delimiter, decimal=decimal)
        return table, ReadFormat("csv", delimiter, decimal, encoding)
    except FileNotFoundError as exc:
        raise DataError(f"{path}: file not found") from exc
    except DataError:
        raise
    except (OSError, ValueError, pd.errors.ParserError, csv.Error) as exc:
        raise DataError(f"{path}: cannot read as a table ({exc})") from exc


def _read_excel(path: Path) -> tuple[pd.DataFrame, ReadFormat]:
    try:
        import openpyxl  # noqa: F401
    except ImportError:  # pragma: no cover - openpyxl is a dependency
        raise DataError(
            f"{path}: reading Excel files needs openpyxl (pip install openpyxl)"
        ) from None
    try:
        with pd.ExcelFile(path, engine="openpyxl") as book:
            sheets = list(book.sheet_names)
            if not sheets:
                raise DataError(f"{path}: the workbook has no sheet")
            table = pd.read_excel(book, sheet_name=sheets[0])
    except DataError:
        raise
    except Exception as exc:  # openpyxl raises many kinds on a damaged file
        raise DataError(f"{path}: cannot read as an Excel workbook ({exc})") from exc
    return table, ReadFormat("excel", sheet=str(sheets[0]))


def describe_source(path: Path) -> str:
    """How :func:`read_table_file` reads ``path`` (a file, or a folder of CSV files), in one
    phrase, without reading the whole table."""
    if path.is_dir():
        files = sorted(path.glob("*.csv"))
        if not files:
            return "a folder"
        return f"{len(files)} files, each {describe_source(files[0])}"
    suffix = path.suffix.lower()
    if suffix in PARQUET_SUFFIXES:
        return ReadFormat("parquet").text
    if suffix in EXCEL_SUFFIXES:
        try:
            with pd.ExcelFile(path, engine="openpyxl") as book:
                sheets = list(book.sheet_names)
        except Exception:  # the read itself succeeded; this is only its description
            return "Excel workbook"
        more = f" (first of {len(sheets)})" if len(sheets) > 1 else ""
        return f"Excel workbook, sheet {sheets[0]!r}{more}" if sheets else "Excel workbook"
    try:
        text, encoding = _decode(path.read_bytes()[:65536])
    except OSError:
        return "CSV"
    delimiter, decimal = sniff_csv(text)
    return ReadFormat("csv", delimiter, decimal, encoding).text

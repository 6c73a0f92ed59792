"""Reading delimited text tables as labs export them: the layer below the column
and unit resolution of :mod:`optocell.fit.columns`.

What is accepted:

* **encodings**: UTF-8 (with or without BOM), UTF-16/UTF-32 with a BOM (Excel's "Unicode
  text"), UTF-16 without BOM when every other byte is NUL; text that is not UTF-8 is read as
  Windows-1252 (Excel's default on Windows) with a note. Excel workbooks (.xlsx, .xls) and
  other binary files are refused with one line saying to export CSV.
* **delimiters**: tab, semicolon, comma, then runs of whitespace, tried in this order; the
  first that splits the header and every data row into the same number (≥ 2) of fields wins.
  Fields may be quoted (``"Time (min)"``). A trailing delimiter on every line (an empty last
  column) is dropped.
* **decimal commas** (``0,53``) when the delimiter is not a comma: every numeric field is read
  with the comma as decimal point (recorded in the notes).
* **comments and blank lines**: lines starting with ``#`` and empty lines are skipped; line
  numbers in messages are the file's own (1-based).
* **header-less files**: when the first row holds only numbers the file has no header and the
  column names must be given (``columns=``, the CLI's ``--columns``); given names also replace
  an existing header (noted).

Refused (one-line :class:`~optocell.errors.InputError` starting with the file name): missing
file, a folder, empty file, header without data rows, a single column, rows with a different
number of fields than the header (naming the line and the delimiter), duplicate column names.
"""

from __future__ import annotations

import csv
import hashlib
import io
import logging
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

from ..errors import InputError

__all__ = ["RawTable", "read_raw_table", "parse_number", "is_number", "decode", "DELIMITER_NAMES", "MISSING"]

log = logging.getLogger(__name__)

#: delimiters tried, in order (``None`` = runs of whitespace)
DELIMITERS = ("\t", ";", ",", None)
DELIMITER_NAMES = {"\t": "tab", ";": "semicolon", ",": "comma", None: "whitespace"}
#: texts read as a missing value
MISSING = ("", "nan", "na", "n/a", "null", "none", "-")

_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")
_DECIMAL_COMMA = re.compile(r"^[+-]?(\d+,\d*|,\d+)([eE][+-]?\d+)?$")
_SPECIAL = ("inf", "+inf", "-inf", "infinity", "+infinity", "-infinity")


@dataclass(frozen=True)
class RawTable:
    """A table's text cells (stripped) with the facts of how it was read."""

    source: str  #: the path as given
    name: str  #: the file name
    sha256: str
    header: tuple  #: column names (from the file or ``columns=``)
    rows: tuple  #: tuple of tuples of str, one per data row
    lines: tuple  #: the file's line number (1-based) of each data row
    delimiter: str  #: "comma", "semicolon", "tab" or "whitespace"
    encoding: str
    decimal_comma: bool
    header_from: str  #: "file" or "columns option"
    notes: tuple = field(default_factory=tuple)
    replaced_header: tuple = ()  #: the file's own header when ``columns=`` replaced it

    def info(self) -> dict:
        return {"file": self.source, "file_name": self.name, "sha256": self.sha256, "encoding": self.encoding,
                "delimiter": self.delimiter, "decimal_comma": self.decimal_comma, "header": self.header_from,
                "columns_in_file": list(self.header)}


# --------------------------------------------------------------------------- numbers
def is_number(text: str) -> bool:
    s = text.strip()
    return bool(_NUMBER.match(s)) or s.lower() in _SPECIAL


def parse_number(text: str, decimal_comma: bool) -> Optional[float]:
    """The value of one cell: a float (``nan`` for a missing value), or None if not a number."""
    s = text.strip()
    if s.lower() in MISSING:
        return float("nan")
    if decimal_comma and "," in s:
        if "." in s:
            return None  # "1.234,5": thousands separators are not guessed
        s = s.replace(",", ".")
    try:
        return float(s)
    except ValueError:
        return None


# --------------------------------------------------------------------------- decoding
def decode(data: bytes, name: str) -> tuple[str, str, list]:
    """``(text, encoding, notes)`` of a file's bytes (see module docstring)."""
    notes = []
    if data[:2] == b"PK" or data[:8] == b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1":
        raise InputError(f"{name}: is an Excel workbook (or another zip/OLE file), not a text table; "
                         "export it as CSV (comma, semicolon or tab separated)")
    boms = ((b"\xef\xbb\xbf", "utf-8-sig"), (b"\xff\xfe\x00\x00", "utf-32"), (b"\x00\x00\xfe\xff", "utf-32"),
            (b"\xff\xfe", "utf-16"), (b"\xfe\xff", "utf-16"))
    enc = next((e for b, e in boms if data.startswith(b)), None)
    if enc is None and b"\x00" in data[:4096]:
        head = data[:4096]
        if head[1::2].count(0) > 0.9 * len(head[1::2]):
            enc = "utf-16-le"
        elif head[0::2].count(0) > 0.9 * len(head[0::2]):
            enc = "utf-16-be"
        else:
            raise InputError(f"{name}: is a binary file (NUL bytes), not a text table; export it as CSV")
        notes.append(f"read as {enc} without byte-order mark")
    if enc is not None:
        try:
            return data.decode(enc), enc, notes
        except UnicodeDecodeError as exc:
            raise InputError(f"{name}: is not valid {enc} text (byte {exc.start}); save it as UTF-8 CSV") from None
    try:
        return data.decode("utf-8"), "utf-8", notes
    except UnicodeDecodeError:
        pass
    try:
        text = data.decode("cp1252")
        enc = "cp1252"
    except UnicodeDecodeError:
        text = data.decode("latin-1")
        enc = "latin-1"
    notes.append(f"not UTF-8: read as {enc}")
    log.info("%s: not UTF-8, read as %s", name, enc)
    return text, enc, notes


# --------------------------------------------------------------------------- splitting
def _split(texts: Sequence[str], delim) -> list[list[str]]:
    if delim is None:
        return [t.split() for t in texts]
    return [[c.strip() for c in r] for r in csv.reader(io.StringIO("\n".join(texts)), delimiter=delim)]


def _detect_delimiter(texts: Sequence[str], name: str) -> tuple[object, list[list[str]], Optional[int]]:
    """``(delimiter, rows, bad)``: the first delimiter splitting every line into the same number
    (≥ 2) of fields (``bad`` None); else the best guess and the index of its first bad line."""
    tried = []
    for d in DELIMITERS:
        try:
            rows = _split(texts, d)
        except csv.Error:
            continue
        if len(rows) != len(texts):  # quoted newlines: not a table of ours
            continue
        rows = _drop_trailing_empty(rows)
        counts = [len(r) for r in rows]
        if counts[0] >= 2 and all(c == counts[0] for c in counts):
            return d, rows, None
        tried.append((d, rows))
    # nothing consistent: report the best guess (most header fields) with the first bad line
    if not tried:  # every delimiter failed in the csv parser (e.g. a field over its 128 kB limit)
        raise InputError(f"{name}: is not a delimited table (a field is longer than {csv.field_size_limit()} "
                         "characters, or quotes do not match)")
    d, rows = max(tried, key=lambda dr: (len(dr[1][0]), -DELIMITERS.index(dr[0])))
    if len(rows[0]) < 2:
        raise InputError(f"{name}: found a single column (tried comma, semicolon, tab and whitespace as delimiter); "
                         "a curve needs at least time and energy columns")
    return d, rows, next(k for k, r in enumerate(rows) if len(r) != len(rows[0]))


def _drop_trailing_empty(rows: list[list[str]]) -> list[list[str]]:
    if rows and all(len(r) >= 2 and r[-1] == "" for r in rows) and len({len(r) for r in rows}) == 1:
        return [r[:-1] for r in rows]
    return rows


#: largest data table read [bytes] (1e6 rows of a few columns are ~50 MB)
MAX_FILE_BYTES = 1_000_000_000


def read_raw_table(path, columns: Optional[Sequence[str]] = None) -> RawTable:
    """Read a delimited text table (see module docstring); ``columns``: names for a header-less
    file (a sequence, or one comma-separated string)."""
    p = Path(path)
    name = str(p)
    if not p.exists():
        raise InputError(f"{name}: file not found")
    if p.is_dir():
        raise InputError(f"{name}: is a folder, expected a CSV file")
    if not p.is_file():  # /dev/zero, a pipe: reading would never end
        raise InputError(f"{name}: is not a regular file, expected a CSV file")
    if not os.access(p, os.R_OK):  # chmod 000 (a user's, not root's): an input error, not exit 2
        raise InputError(f"{name}: cannot read the file (permission denied)")
    if p.stat().st_size > MAX_FILE_BYTES:
        raise InputError(f"{name}: is {p.stat().st_size / 1e6:.0f} MB, more than the {MAX_FILE_BYTES / 1e6:.0f} MB "
                         "a data table may have")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"{name}: cannot read the file ({exc.strerror or exc})") from None
    digest = hashlib.sha256(data).hexdigest()
    text, enc, notes = decode(data, name)
    if text.startswith("\ufeff"):
        text = text[1:]
    numbered = [(k + 1, ln) for k, ln in enumerate(text.splitlines())
                if ln.strip() and not ln.lstrip().startswith("#")]
    if not numbered:
        raise InputError(f"{name}: the file is empty (expected a header row and data rows)")
    texts = [ln for _, ln in numbered]
    delim, rows, bad = _detect_delimiter(texts, name)
    if bad is not None:
        raise InputError(f"{name}: line {numbered[bad][0]} has {len(rows[bad])} fields, the first line has "
                         f"{len(rows[0])} (delimiter: {DELIMITER_NAMES[delim]})")
    first_numeric = all(is_number(c) or c.strip().lower() in MISSING for c in rows[0]) and any(is_number(c) for c in rows[0])
    names = _column_names(columns, len(rows[0]), name)
    if names is None:
        if first_numeric:
            raise InputError(f"{name}: the first line holds numbers, not column names (no header row); give the "
                             f"names with `columns`, e.g. `columns` time_min,strain_energy_J")
        header, body, lines, header_from = tuple(rows[0]), rows[1:], [n for n, _ in numbered[1:]], "file"
    else:
        if first_numeric:
            header, body, lines = names, rows, [n for n, _ in numbered]
        else:
            header, body, lines = names, rows[1:], [n for n, _ in numbered[1:]]
            notes.append(f"header {', '.join(rows[0])} replaced by --columns")
        header_from = "columns option"
    if not body:
        raise InputError(f"{name}: the file has a header but no data rows")
    _check_names(header, name)
    decimal_comma = delim != "," and any(_DECIMAL_COMMA.match(c) for r in body for c in r)
    if decimal_comma:
        notes.append("decimal commas read as decimal points")
    log.debug("%s: %s, delimiter %s, %d rows", name, enc, DELIMITER_NAMES[delim], len(body))
    return RawTable(source=name, name=p.name, sha256=digest, header=tuple(header), rows=tuple(map(tuple, body)),
                    lines=tuple(lines), delimiter=DELIMITER_NAMES[delim], encoding=enc, decimal_comma=decimal_comma,
                    header_from=header_from, notes=tuple(notes),
                    replaced_header=tuple(rows[0]) if names is not None and not first_numeric else ())


def _column_names(columns, n_fields: int, name: str) -> Optional[tuple]:
    if columns is None:
        return None
    if isinstance(columns, str):
        columns = [c for c in columns.split(",")]
    names = tuple(str(c).strip() for c in columns)
    if len(names) != n_fields or any(not c for c in names):
        raise InputError(f"columns: gives {len(names)} name(s) ({', '.join(names)}) but {name} has {n_fields} "
                         "columns; give one non-empty name per column, comma-separated")
    return names


def _check_names(header: Sequence[str], name: str) -> None:
    seen: dict = {}
    for j, h in enumerate(header):
        if not h:
            continue
        if h in seen:
            raise InputError(f"{name}: column name {h!r} appears twice (columns {seen[h] + 1} and {j + 1}); "
                             "rename one of them")
        seen[h] = j

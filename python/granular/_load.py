"""Reading a finished ``granular compare`` / ``reproduce`` directory into pandas."""

from __future__ import annotations

import csv
import io
import json
import os
import re
from dataclasses import dataclass, field

_UNITS = re.compile(r"\s*([^,\[]+?)\s*\[([^\]]*)\]")


def _read_text(path: str) -> str:
    """The whole file as UTF-8 text; any failure is a ValueError that names the path."""
    if os.path.islink(path) and not os.path.exists(path):
        raise ValueError(f"{path}: a dangling symbolic link, not a table of the workbench")
    if not os.path.isfile(path):
        raise ValueError(f"{path}: not a regular file, not a table of the workbench")
    try:
        with open(path, encoding="utf-8", newline="") as f:
            return f.read()
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text, not a table of the workbench ({exc.reason} at byte "
                         f"{exc.start})") from None
    except OSError as exc:
        raise ValueError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def _check_complete(path: str, text: str) -> None:
    """The workbench writes every row whole with a final newline: a file cut off (a run killed while
    writing, a partial copy) ends without one or with a short row, and pandas would load the rows
    before the cut silently."""
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].startswith("#")]
    if not rows:
        return
    if not text.endswith("\n"):
        raise ValueError(f"{path}: cut off mid-row (no newline after the last row, {len(rows) - 1} rows "
                         f"read): not a complete table")
    width = len(rows[0])
    for k, r in enumerate(rows[1:], start=1):
        if len(r) != width:
            raise ValueError(f"{path}: row {k} has {len(r)} fields, the header {width}: not a complete table")


def _read_csv(path: str):
    import pandas as pd

    text = _read_text(path)
    _check_complete(path, text)
    units: dict[str, str] = {}
    first = text.split("\n", 1)[0]
    if first.startswith("# units:"):
        for m in _UNITS.finditer(first[len("# units:"):]):
            units[m.group(1)] = m.group(2)
    try:
        df = pd.read_csv(io.StringIO(text), comment="#")
    except Exception as exc:  # pandas raises several types; name the file
        raise ValueError(f"{path}: not a table of the workbench ({exc})") from None
    df.attrs["units"] = units
    df.attrs["path"] = path
    return df


@dataclass
class Run:
    """One result directory: ``tables`` maps each CSV's stem (``comparison``, ``sonine``,
    ``distribution``, ``correlations``, ...) to a DataFrame; ``run`` is run.json (scene, version,
    machine, per-task seeds and timings), also attached to every DataFrame as ``df.attrs["run"]``;
    each DataFrame's ``attrs["units"]`` maps its columns to their units."""

    path: str
    tables: dict = field(default_factory=dict)
    run: dict = field(default_factory=dict)

    def __getattr__(self, name):
        tables = self.__dict__.get("tables", {})
        if name in tables:
            return tables[name]
        raise AttributeError(f"{self.__dict__.get('path', '?')} has no table '{name}' "
                             f"(tables: {', '.join(sorted(tables)) or 'none'})")

    def __repr__(self):
        return f"Run({self.path!r}, tables={sorted(self.tables)})"


def load(path: str) -> Run:
    """The CSV tables and run.json of a ``granular compare --out DIR`` (or one part of
    ``granular reproduce``) directory. A ``reproduce`` directory with one subdirectory per part
    gives a dict of part name to Run."""
    if not os.path.isdir(path):
        raise ValueError(f"{path}: no such directory")
    has_run = os.path.isfile(os.path.join(path, "run.json"))
    if not has_run:
        parts = {d: load(os.path.join(path, d)) for d in sorted(os.listdir(path))
                 if os.path.isfile(os.path.join(path, d, "run.json"))}
        if parts:
            return parts
        raise ValueError(f"{path}: no run.json here or in a subdirectory: not a result directory")
    try:
        run = json.loads(_read_text(os.path.join(path, "run.json")))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{os.path.join(path, 'run.json')}: {exc}") from None
    r = Run(path=path, run=run)
    for name in sorted(os.listdir(path)):
        if name.endswith(".csv"):
            df = _read_csv(os.path.join(path, name))
            df.attrs["run"] = run
            r.tables[name[:-4]] = df
    return r

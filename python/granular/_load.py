"""Reading a finished ``granular compare`` / ``reproduce`` directory into pandas."""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field

_UNITS = re.compile(r"\s*([^,\[]+?)\s*\[([^\]]*)\]")


def _read_csv(path: str):
    import pandas as pd

    units: dict[str, str] = {}
    with open(path, encoding="utf-8") as f:
        first = f.readline()
    if first.startswith("# units:"):
        for m in _UNITS.finditer(first[len("# units:"):]):
            units[m.group(1)] = m.group(2)
    try:
        df = pd.read_csv(path, comment="#")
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
    with open(os.path.join(path, "run.json"), encoding="utf-8") as f:
        try:
            run = json.load(f)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{os.path.join(path, 'run.json')}: {exc}") from None
    r = Run(path=path, run=run)
    for name in sorted(os.listdir(path)):
        if name.endswith(".csv"):
            df = _read_csv(os.path.join(path, name))
            df.attrs["run"] = run
            r.tables[name[:-4]] = df
    return r

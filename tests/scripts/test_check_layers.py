#!/usr/bin/env python3
"""scripts/check-layers: passes on the tree, and on a copy of the tree's layout with planted
includes it names every file and line that runs against the layering (a layer above, a peer
engine, an engine in the estimators, a header no layer owns) and nothing else. Plain python3."""
import os
import pathlib
import subprocess
import sys
import tempfile

source = pathlib.Path(os.environ.get("GRANULAR_SOURCE",
                                     pathlib.Path(__file__).resolve().parent.parent.parent))
script = source / "scripts" / "check-layers"
failures = []


def run(root):
    r = subprocess.run([sys.executable, str(script), str(root)], capture_output=True, text=True)
    return r.returncode, r.stdout


code, out = run(source)
if code != 0:
    failures.append(f"the tree itself fails:\n{out}")

planted = {
    # file: (include line, must be reported?)
    "compare/stats/src/a.cpp": ('#include "granular/compare/harness/runner.hpp"', True),
    "compare/stats/src/b.cpp": ('#include "granular/md/simulation.hpp"', True),
    "compare/stats/src/c.cpp": ('#include "granular/theory/sonine.hpp"', False),
    "compare/base/include/granular/compare/base/d.hpp": ('#include "granular/compare/stats/tail.hpp"', True),
    "dsmc/src/e.cpp": ('#include "granular/md/params.hpp"', True),
    "theory/src/f.cpp": ('#include "granular/dsmc/gas.hpp"', True),
    "md/src/g.cpp": ('#include "granular/core/rng.hpp"', False),
    "compare/analysis/src/h.cpp": ('#include "granular/compare/figures/figures.hpp"', True),
    "compare/harness/src/i.cpp": ('#include "granular/compare/analysis/tables.hpp"', True),
    "compare/harness/src/j.cpp": ('#include "granular/compare/stats/tail.hpp"', False),
    "compare/cli/k.cpp": ('#include "granular/compare/analysis/tables.hpp"', False),
    "core/include/granular/core/l.hpp": ('#include "granular/theory/enskog.hpp"', True),
    "compare/figures/src/m.cpp": ('#include "granular/compare/nowhere.hpp"', True),
    "tests/md/n.cpp": ('#include "granular/compare/harness/runner.hpp"', False),
}
with tempfile.TemporaryDirectory() as tmp:
    root = pathlib.Path(tmp)
    for rel, (line, _) in planted.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("// planted\n#include <vector>\n" + line + "\n")
    code, out = run(root)
    if code != 1:
        failures.append(f"planted violations: exit {code}, expected 1")
    for rel, (line, bad) in planted.items():
        reported = f"{rel}:3:" in out
        if reported != bad:
            failures.append(f"{rel}: {'not reported' if bad else 'reported though allowed'}\n{out}")

if failures:
    print("\n".join(failures))
    print(f"0 passed, {len(failures)} failed")
    sys.exit(1)
print("check-layers: tree clean, every planted include reported with its line, allowed ones not")

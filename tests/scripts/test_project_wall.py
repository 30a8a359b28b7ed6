#!/usr/bin/env python3
"""scripts/project-wall: the LPT schedule of known task times, its lower
bound, and its refusals (no point files, a file without seconds)."""
import json
import os
import pathlib
import subprocess
import sys
import tempfile

SOURCE = pathlib.Path(os.environ.get("GRANULAR_SOURCE", pathlib.Path(__file__).resolve().parents[2]))
SCRIPT = SOURCE / "scripts" / "project-wall"


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True)


def table_rows(out):
    """The table's rows: cores -> [wall, bound, efficiency]."""
    rows = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) == 4 and f[0].isdigit():
            rows[f[0]] = f[1:]
    return rows


def main():
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        points = pathlib.Path(tmp, "run", "points")
        points.mkdir(parents=True)
        # Tasks 5, 4, 3, 3, 3 s: longest first on 2 cores gives loads 5+3=8 and 4+3+3=10 (the
        # optimum is 9: LPT is a heuristic), bound max(18/2, 5) = 9, efficiency 18/20 = 90 %.
        for k, s in enumerate([5, 4, 3, 3, 3]):
            (points / f"md_r{k}.json").write_text(json.dumps({"method": "md", "e": 0.1, "nu": 0.2,
                                                              "replica": k, "seconds": s}))
        r = run(str(pathlib.Path(tmp, "run")), "--cores", "1,2,8")
        if r.returncode != 0:
            failures.append(f"exit {r.returncode}: {r.stderr}")
        rows = table_rows(r.stdout)
        expect = {"1": ["18", "18", "100%"], "2": ["10", "9", "90%"], "8": ["5", "5", "45%"]}
        if rows != expect:
            failures.append(f"rows {rows} != {expect}\n{r.stdout}")
        if "5 tasks, 18 s in all, longest 5 s (md e=0.1 nu=0.2 r0)" not in r.stdout:
            failures.append("summary line: " + r.stdout)
        # --speedup 2 halves every time.
        r = run(str(pathlib.Path(tmp, "run")), "--cores", "2", "--speedup", "2")
        if table_rows(r.stdout) != {"2": ["5", "4", "90%"]}:  # 4.5 s, printed to whole seconds
            failures.append("speedup: " + r.stdout)
        # A committed result directory (run.json, no points/): its runs are the tasks.
        committed = pathlib.Path(tmp, "committed", "part")
        committed.mkdir(parents=True)
        (committed / "run.json").write_text(json.dumps({"runs": [
            {"method": "md", "e": 0.5, "nu": 0.1, "seconds": 7}, {"method": "dsmc-hs", "e": 0.5, "nu": 0.1,
                                                                   "seconds": 2}]}))
        r = run(str(pathlib.Path(tmp, "committed")), "--cores", "2")
        if table_rows(r.stdout) != {"2": ["7", "7", "64%"]}:
            failures.append("run.json: " + r.stdout + r.stderr)
        # No point files, a point file without seconds, bad cores: refused.
        empty = pathlib.Path(tmp, "empty")
        empty.mkdir()
        if run(str(empty)).returncode != 2:
            failures.append("an empty directory was not refused")
        (points / "bad.json").write_text(json.dumps({"method": "md"}))
        r = run(str(pathlib.Path(tmp, "run")))
        if r.returncode == 0 or "no 'seconds'" not in r.stderr:
            failures.append(f"a file without seconds: {r.returncode} {r.stderr}")
        if run(str(empty), "--cores", "0").returncode != 2:
            failures.append("--cores 0 was not refused")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

import csv
import io
import os
import subprocess

import pytest


def cli_path():
    path = os.environ.get("GRANULAR_CLI")
    if not path or not os.path.exists(path):
        pytest.skip("GRANULAR_CLI (the granular executable) is not set; run the tests through ctest")
    return path


def run_cli(*args):
    """Runs `granular ARGS --format csv` and returns its rows as dicts of strings."""
    out = subprocess.run([cli_path(), *args, "--format", "csv"], check=True, capture_output=True, text=True).stdout
    lines = [l for l in out.splitlines() if not l.startswith("#")]
    return list(csv.DictReader(io.StringIO("\n".join(lines))))

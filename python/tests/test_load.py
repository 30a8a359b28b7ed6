"""granular.load on the committed small reproduction and on a fresh compare run."""
import os
import subprocess

import pytest

import granular
from conftest import cli_path

SOURCE = os.environ.get("GRANULAR_SOURCE", os.path.join(os.path.dirname(__file__), "..", ".."))


def test_load_committed_reproduction():
    parts = granular.load(os.path.join(SOURCE, "docs", "reproduction", "small"))
    assert "fig-a2-vs-e" in parts
    run = parts["fig-a2-vs-e"]
    cmp = run.comparison
    assert {"e", "nu", "a2_md", "a2_md_se", "md_minus_dsmc"} <= set(cmp.columns)
    assert cmp.attrs["units"]["md_minus_dsmc_pct"] == "%"
    assert cmp.attrs["run"]["scene"] == run.run["scene"]
    assert len(run.sonine) > 0


def test_load_fresh_run(tmp_path):
    out = tmp_path / "q"
    subprocess.run([cli_path(), "compare", "quick", "--out", os.fspath(out), "--set", "scene.methods=theory-hs",
                    "--set", "scene.e=0.5", "--set", "scene.nu=0.1"], check=True, capture_output=True)
    run = granular.load(os.fspath(out))
    assert list(run.comparison["e"]) == [0.5]
    assert "version" in run.run


def test_load_errors_name_the_path(tmp_path):
    with pytest.raises(ValueError, match="no such directory"):
        granular.load(os.fspath(tmp_path / "missing"))
    with pytest.raises(ValueError, match="not a result directory"):
        granular.load(os.fspath(tmp_path))
    (tmp_path / "run.json").write_text("{not json")
    with pytest.raises(ValueError, match="run.json"):
        granular.load(os.fspath(tmp_path))

"""Replicas from Python (issue 31, items 1 and 5): the module runs no scenes, so
granular.stats gives the CLI's replica seeds, snapshot shares and the
between/within standard errors; bad values raise ValueError naming them."""

import math

import pytest

import granular


def test_snapshot_shares_add_up_remainder_first():
    for snapshots in (2, 7, 50):
        for m in range(1, snapshots // 2 + 1):
            shares = [granular.stats.replica_snapshots(snapshots, m, k) for k in range(m)]
            assert sum(shares) == snapshots
            assert shares == sorted(shares, reverse=True)
            assert max(shares) - min(shares) <= 1


def test_replica_seeds_keep_replica_zero_and_never_repeat():
    assert granular.stats.replica_seed(1234, 0) == 1234
    seeds = {granular.stats.replica_seed(s, k) for s in (1, 2) for k in range(200)}
    assert len(seeds) == 400


def test_spread_between_within_ratio():
    d = granular.stats.replica_spread([1.0, 2.0, 3.0], [0.5, 0.5, 0.5])
    assert d["mean"] == 2.0
    assert d["se_between"] == pytest.approx(1.0 / math.sqrt(3.0), rel=1e-15)
    assert d["se_within"] == pytest.approx(math.sqrt(3 * 0.25) / 3, rel=1e-15)
    assert d["se_ratio"] == pytest.approx(d["se_between"] / d["se_within"], rel=1e-15)
    assert math.isnan(granular.stats.replica_spread([1.0], [0.1])["se_between"])


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: granular.stats.replica_snapshots(10, 0, 0), "replicas = 0"),
        (lambda: granular.stats.replica_snapshots(10, 10001, 0), "replicas = 10001"),
        (lambda: granular.stats.replica_snapshots(10, 2, 2), "replica = 2"),
        (lambda: granular.stats.replica_seed(1, -1), "replica = -1"),
        (lambda: granular.stats.replica_spread([], []), "replicas = 0"),
        (lambda: granular.stats.replica_spread([1.0, 2.0], [0.1]), "differ in length"),
    ],
)
def test_bad_values_raise_value_error_naming_them(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_non_integer_replicas_raise_type_error():
    with pytest.raises(TypeError):
        granular.stats.replica_snapshots(10, 2.5, 0)

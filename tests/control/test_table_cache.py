"""The cache of built foot-placement tables: the same table back, and rebuilt when unusable."""

from __future__ import annotations

import numpy as np
import pytest

from gaitlib.alip import SyntheticGaitSpec, TableGridSpec, synthetic_gait
from gaitlib.control.table_cache import placement_table

GRID = TableGridSpec(n_time=5, n_L=5)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GAITLIB_CACHE_DIR", str(tmp_path))
    return tmp_path / "placement_tables"


def test_a_cached_table_is_the_table_that_was_built(cache):
    """Built once (one file appears), read back the second time: identical grids and values."""
    step = synthetic_gait(SyntheticGaitSpec(n_samples=11)).lateral
    built = placement_table(step, GRID)
    assert len(list(cache.glob("*.npz"))) == 1
    again = placement_table(step, GRID)
    for key, value in built.to_arrays().items():
        np.testing.assert_array_equal(again.to_arrays()[key], value)
    other = placement_table(step, TableGridSpec(n_time=5, n_L=7))  # another grid: its own
    assert other.y_des_m.shape != built.y_des_m.shape
    assert len(list(cache.glob("*.npz"))) == 2


def test_an_unreadable_entry_is_rebuilt_not_loaded(cache):
    step = synthetic_gait(SyntheticGaitSpec(n_samples=11)).lateral
    built = placement_table(step, GRID)
    (entry,) = cache.glob("*.npz")
    entry.write_bytes(b"not a table")
    rebuilt = placement_table(step, GRID)
    np.testing.assert_array_equal(rebuilt.y_des_m, built.y_des_m)
    assert entry.read_bytes() != b"not a table"


def test_the_alip_pivot_is_part_of_the_key(cache, monkeypatch):
    """Another pivot name gives another entry (tables about another point are not reused)."""
    import gaitlib.control.table_cache as table_cache

    step = synthetic_gait(SyntheticGaitSpec(n_samples=11)).lateral
    placement_table(step, GRID)
    monkeypatch.setattr(table_cache, "PIVOT_NAME", "sole-midpoint")
    placement_table(step, GRID)
    assert len(list(cache.glob("*.npz"))) == 2

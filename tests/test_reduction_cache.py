"""The on-disk reduction cache (ttb_core.bridge.cache): computed once, then the same bits for every caller."""
from __future__ import annotations

import numpy as np

from ttb_core.bridge import cache
from ttb_core.track.track_bridge import simple_span_bridge


def _span(calls: list):
    def compute():
        calls.append(1)
        return simple_span_bridge(32.0, 0.0, 3.5e10, 8.0, 80.0, 5.0e4, 6, 0.02, 1)
    return compute


def _same(a, b) -> bool:
    return (np.array_equal(a.frequencies_hz, b.frequencies_hz) and np.array_equal(a.phi_interface, b.phi_interface)
            and np.array_equal(a.phi_monitor, b.phi_monitor) and a.monitor_names == b.monitor_names)


def test_the_first_call_publishes_and_every_call_loads_the_same_file(tmp_path, monkeypatch):
    monkeypatch.setenv("TTB_CACHE_DIR", str(tmp_path))
    calls = []
    key = cache.cache_key("span", 32.0)
    a = cache.cached_reduction("span", key, _span(calls))
    b = cache.cached_reduction("span", key, _span(calls))
    assert len(calls) == 1 and _same(a, b)
    assert [p.name for p in tmp_path.iterdir()] == [f"span-{key}.npz"]        # no temporary file left
    assert cache.cache_key("span", 32.0) == key != cache.cache_key("span", 24.0)


def test_a_damaged_file_is_reduced_again_and_replaced(tmp_path, monkeypatch):
    monkeypatch.setenv("TTB_CACHE_DIR", str(tmp_path))
    key = cache.cache_key("span", 1)
    (tmp_path / f"span-{key}.npz").write_bytes(b"not an npz")
    calls = []
    a = cache.cached_reduction("span", key, _span(calls))
    assert len(calls) == 1 and _same(a, cache.cached_reduction("span", key, _span(calls))) and len(calls) == 1


def test_the_cache_can_be_switched_off(tmp_path, monkeypatch):
    monkeypatch.setenv("TTB_CACHE_DIR", "off")
    calls = []
    cache.cached_reduction("span", "k", _span(calls))
    cache.cached_reduction("span", "k", _span(calls))
    assert len(calls) == 2 and cache.cache_dir() is None

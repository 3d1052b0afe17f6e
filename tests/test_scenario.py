"""Scenario validation: each invalid case gets one clear error naming the key, and nothing is written."""
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from conftest import quick_raw, scenario_from
from ttb_core.scenario import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]


def write(tmp_path, raw, name="s.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(raw))
    return p


def modified(**path_values):
    raw = quick_raw()
    for path, value in path_values.items():
        *parents, last = path.split("__")
        d = raw
        for k in parents:
            d = d.setdefault(k, {})
        d[last] = value
    return raw


CASES = [
    # (modification, key named in the message, words of the expected form)
    (dict(vehicle__speed_kmhh=350), "vehicle.speed_kmhh", "unknown key"),
    (dict(dt_s="fast"), "dt_s", "wrong type"),
    (dict(dt_s=0.0), "dt_s", "out of range"),
    (dict(dt_s=-1e-4), "dt_s", "out of range"),
    (dict(vehicle__n_cars=1.5), "vehicle.n_cars", "wrong type"),
    (dict(vehicle__overrides={"car_body_mass_kg": -40840.0}), "vehicle.overrides.car_body_mass_kg", "out of range"),
    (dict(vehicle__overrides={"primary_vertical_stiffness_npm": 0}), "vehicle.overrides.primary_vertical_stiffness_npm",
     "out of range"),
    (dict(track_bridge__second_moment_m4=-10.0), "track_bridge.second_moment_m4", "out of range"),
    (dict(track_bridge__mass_per_length_kgm=True), "track_bridge.mass_per_length_kgm", "wrong type"),
    (dict(track_bridge__irregularity={"kind": "file", "path": "missing.csv"}), "track_bridge.irregularity.path",
     "file not found"),
    (dict(vehicle__parameters="no/such/params.yaml"), "vehicle.parameters", "file not found"),
    (dict(track_bridge__irregularity={"kind": "spectral"}), "track_bridge.irregularity.kind", "out of range"),
]


@pytest.mark.parametrize("mod, key, words", CASES, ids=[c[1] + ":" + c[2] for c in CASES])
def test_invalid_scenario_is_refused_with_the_key_and_nothing_is_written(tmp_path, mod, key, words):
    path = write(tmp_path, modified(**mod))
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    msg = str(e.value)
    assert e.value.key == key and key in msg and words in msg and str(path) in msg
    assert "expected" in msg or "not found" in msg
    # the command line: exit code 2, the message, and no bag directory anywhere
    out = tmp_path / "run-out"
    r = subprocess.run([sys.executable, "-m", "ttb_nodes.cli", "run", str(path), "--out", str(out), "--quiet"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode == 2, r.stderr
    assert key in r.stderr and "Traceback" not in r.stderr
    assert not out.exists() and not (tmp_path / "bags").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_yaml_exponents_without_sign_are_numbers(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text((ROOT / "ttb_core/data/scenarios/quick.yaml").read_text().replace("3.45e10", "3.5e10"))
    assert load_scenario(p).section("track_bridge")["youngs_modulus_pa"] == 3.5e10


def test_an_existing_bag_directory_is_never_overwritten(tmp_path):
    out = tmp_path / "earlier-run"
    out.mkdir()
    (out / "metadata.yaml").write_text("precious")
    r = subprocess.run([sys.executable, "-m", "ttb_nodes.cli", "run", "quick", "--out", str(out), "--quiet",
                        "--duration", "0.01"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "exists already" in r.stderr and str(out) in r.stderr
    assert [p.name for p in out.iterdir()] == ["metadata.yaml"] and (out / "metadata.yaml").read_text() == "precious"


def test_saved_scenario_loads_back_equal(tmp_path):
    sc = scenario_from(modified(vehicle__overrides={"car_body_mass_kg": 41000.0}))
    sc.save(tmp_path / "scenario.yaml")
    again = load_scenario(tmp_path / "scenario.yaml")
    assert again.data == sc.data and again.vehicle_parameters == sc.vehicle_parameters


def test_unknown_builtin_name_lists_the_builtins():
    with pytest.raises(ScenarioError, match="built-in: ") as e:
        load_scenario("no-such-scenario")
    assert all(name in str(e.value) for name in ("quick", "paper-new", "paper-worn-192k", "train-rigid-track"))

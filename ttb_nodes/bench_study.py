"""``ttb bench study``: wall time of a paper scenario through the node set, against the monolithic runner in the
same run, with the time split per node.

Both runs build the same model and run the same steps. The node set runs in one process (the default layout of
``ttb run``) with the bag written and no Rerun stream. The monolithic runner times every subsystem call, so its
physics split can be compared with the node set's (``run.json``: each node's callback time, physics and io).
The node set's overhead is its wall time minus the monolithic runner's.
"""
from __future__ import annotations

import json
import shutil
import tempfile
import time
from pathlib import Path

from .env import ensure_local_discovery

ensure_local_discovery()

from ttb_core.cosim.model import build_model  # noqa: E402
from ttb_core.scenario import load_scenario  # noqa: E402

from .launcher import run_node_set  # noqa: E402


class _Timed:
    """Wraps a subsystem: every port call booked into ``busy[name]``."""

    def __init__(self, sub, busy: dict, name: str):
        self._sub, self._busy, self._name = sub, busy, name
        busy.setdefault(name, 0.0)

    def __getattr__(self, attr):
        f = getattr(self._sub, attr)
        if attr not in ("wheelsets", "rails", "solve", "monitor", "advance"):
            return f

        def timed(*args):
            t0 = time.perf_counter()
            out = f(*args)
            self._busy[self._name] += time.perf_counter() - t0
            return out
        return timed


def monolithic_timed(scenario, duration_s=None) -> dict:
    """Build and run the model in-process; wall time and the time inside each subsystem's calls."""
    from ttb_core.cosim.runner import MonolithicRunner

    t0 = time.perf_counter()
    model = build_model(scenario, duration_s)
    build_s = time.perf_counter() - t0
    busy: dict = {}
    model.vehicle = _Timed(model.vehicle, busy, "vehicle")
    model.track_bridge = _Timed(model.track_bridge, busy, "track_bridge")
    model.contact = _Timed(model.contact, busy, "contact")
    wall = MonolithicRunner(model).run()
    return dict(steps=model.n_steps, wall_s=wall, build_s=build_s, physics_s=busy)


def bench_study(scenario_ref: str = "paper-new", duration_s: float | None = None, domain_id: int | None = None,
                out=print, keep: str | None = None) -> dict:
    """Node set (one process, bag written) then the monolithic runner, on the same scenario and steps."""
    sc = load_scenario(scenario_ref)
    tmp = Path(tempfile.mkdtemp(prefix="ttb-bench-study-"))
    try:
        run_dir = Path(keep) if keep else tmp / "run"
        t0 = time.perf_counter()
        r = run_node_set(sc, out=run_dir, processes="one", rerun="none", duration_s=duration_s, domain_id=domain_id)
        total_ns = time.perf_counter() - t0
        if not r.ok:
            raise RuntimeError(f"bench study: the node-set run aborted: {r.aborted}")
        doc = json.loads((r.out_dir / "run.json").read_text())
        bag_mb = sum(f.stat().st_size for f in r.out_dir.glob("*.mcap")) / 1e6
        mono = monolithic_timed(sc, duration_s)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    n, dt = r.steps_done, sc.dt
    ns_wall, mono_wall = r.wall_s, mono["wall_s"]
    busy = doc["node_busy_s"]
    us = lambda s: 1e6 * s / n  # noqa: E731
    out(f"ttb bench study: scenario {sc.name}, {n} steps of {dt:g} s (sim {n * dt:.3f} s), one process, bag "
        f"{bag_mb:.0f} MB")
    out(f"{'runner':34s} {'wall s':>9s} {'steps/s':>9s} {'us/step':>9s} {'vs monolithic':>14s}")
    out(f"{'monolithic (no ROS, no bag)':34s} {mono_wall:9.1f} {n / mono_wall:9.0f} {us(mono_wall):9.0f} {1.0:14.2f}")
    out(f"{'node set, one process':34s} {ns_wall:9.1f} {n / ns_wall:9.0f} {us(ns_wall):9.0f} "
        f"{ns_wall / mono_wall:14.2f}")
    out(f"  (node set including model build and start-up: {total_ns:.1f} s; monolithic model build {mono['build_s']:.1f} s)")
    out(f"{'time per step, us':34s} {'physics':>9s} {'io':>9s} {'monolithic':>11s}")
    for node in ("vehicle", "track_bridge", "contact", "logger"):
        b = busy.get(node, {"physics": 0.0, "io": 0.0})
        m = mono["physics_s"].get(node)
        out(f"  {node:32s} {us(b['physics']):9.0f} {us(b['io']):9.0f} {'' if m is None else f'{us(m):11.0f}'}")
    booked = sum(b["physics"] + b["io"] for b in busy.values())
    out(f"  {'middleware, executor, clock (rest)':32s} {us(ns_wall - booked):9.0f}")
    return dict(scenario=sc.name, steps=n, node_set_wall_s=ns_wall, monolithic_wall_s=mono_wall,
                ratio=ns_wall / mono_wall, node_busy_s=busy, monolithic_physics_s=mono["physics_s"], bag_mb=bag_mb)


def bench_convergence(scenario_ref: str = "paper-new", duration_s: float = 0.6, halvings: int = 2,
                      out=print) -> list[dict]:
    """``ttb bench convergence``: the shortened scenario at h, h/2 (, h/4 ...), monolithic; peak wheel-rail
    forces (vertical fz, lateral |fy| over all wheels and steps) and their change from each step to the next."""
    import numpy as np

    from ttb_core.cosim.runner import T_FORCES, run_monolithic
    from ttb_core.scenario import validate

    sc = load_scenario(scenario_ref)
    rows = []
    for i in range(halvings + 1):
        dt = sc.data["dt_s"] / 2 ** i
        raw = dict(sc.data, dt_s=dt, duration_s=duration_s)
        s = validate(raw, sc.source, Path(sc.source).parent)
        t0 = time.perf_counter()
        a = run_monolithic(build_model(s)).arrays()[T_FORCES]
        rows.append(dict(dt_s=dt, steps=int(a["step"].size), fz_max_kn=float(a["fz"].max()) / 1e3,
                         fy_max_kn=float(np.abs(a["fy"]).max()) / 1e3, wall_s=time.perf_counter() - t0))
    out(f"ttb bench convergence: scenario {sc.name}, {duration_s:g} s of sim time, monolithic runner")
    out(f"{'h [s]':>10s} {'steps':>7s} {'max fz kN':>10s} {'change %':>9s} {'max |fy| kN':>12s} {'change %':>9s} "
        f"{'wall s':>7s}")
    for i, r in enumerate(rows):
        cz = cy = ""
        if i:
            p = rows[i - 1]
            cz = f"{100 * (p['fz_max_kn'] / r['fz_max_kn'] - 1):+9.2f}"
            cy = f"{100 * (p['fy_max_kn'] / r['fy_max_kn'] - 1):+9.2f}"
        out(f"{r['dt_s']:10.2e} {r['steps']:7d} {r['fz_max_kn']:10.2f} {cz:>9s} {r['fy_max_kn']:12.3f} {cy:>9s} "
            f"{r['wall_s']:7.1f}")
    out("change % = (peak at the larger step / peak at this step - 1) x 100")
    return rows

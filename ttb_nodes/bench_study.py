"""``ttb bench study``: wall time of a paper scenario through the node set, against the monolithic runner in the
same run, with the time split per node.

Both runs build the same model and run the same steps; ``--pairs N`` runs them N times in turn and takes the
ratio pair by pair (this 2-core machine's speed drifts by 10-30 % between runs). The node set runs in one
process (the default layout of ``ttb run``) with the bag written and no Rerun stream. The monolithic runner times every subsystem call, so its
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


WARMUP_S = 0.005                 # sim time of the warm-up runs (50 steps of paper-new)


def _node_set_timed(sc, duration_s, domain_id, keep: str | None) -> dict:
    """One node-set run (one process, bag written, no Rerun): wall time, run.json, bag size."""
    tmp = Path(tempfile.mkdtemp(prefix="ttb-bench-study-"))
    try:
        run_dir = Path(keep) if keep else tmp / "run"
        t0 = time.perf_counter()
        r = run_node_set(sc, out=run_dir, processes="one", rerun="none", duration_s=duration_s, domain_id=domain_id)
        total = time.perf_counter() - t0
        if not r.ok:
            raise RuntimeError(f"bench study: the node-set run aborted: {r.aborted}")
        doc = json.loads((r.out_dir / "run.json").read_text())
        bag_mb = sum(f.stat().st_size for f in r.out_dir.glob("*.mcap")) / 1e6
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dict(wall_s=r.wall_s, total_s=total, steps=r.steps_done, busy=doc["node_busy_s"], bag_mb=bag_mb)


def bench_study(scenario_ref: str = "paper-new", duration_s: float | None = None, domain_id: int | None = None,
                out=print, keep: str | None = None, pairs: int = 1) -> dict:
    """Node set (one process, bag written) then the monolithic runner, on the same scenario and steps; ``pairs``
    times in turn (node set, monolithic, node set, ...), the ratio taken pair by pair so that it holds when the
    machine's speed drifts. The time split is the mean over the pairs. A short warm-up of both runs first."""
    import statistics

    if int(pairs) < 1:
        raise ValueError(f"pairs = {pairs!r}: expected an integer >= 1")
    sc = load_scenario(scenario_ref)
    # warm-up, not counted: both runners' code paths loaded (numba's cache, the type specialisations of read-only
    # message arrays) before either is timed, so neither pays for the other's first steps
    _node_set_timed(sc, WARMUP_S, domain_id, None)
    monolithic_timed(sc, WARMUP_S)
    runs = []
    for i in range(int(pairs)):
        ns = _node_set_timed(sc, duration_s, domain_id, keep if i == 0 else None)
        mono = monolithic_timed(sc, duration_s)
        runs.append((ns, mono))
    n, dt = runs[0][0]["steps"], sc.dt
    us = lambda s: 1e6 * s / n  # noqa: E731
    out(f"ttb bench study: scenario {sc.name}, {n} steps of {dt:g} s (sim {n * dt:.3f} s), one process, bag "
        f"{runs[0][0]['bag_mb']:.0f} MB" + (f", {len(runs)} pairs in turn" if len(runs) > 1 else ""))
    out(f"{'runner':34s} {'wall s':>9s} {'steps/s':>9s} {'us/step':>9s} {'vs monolithic':>14s}")
    for i, (ns, mono) in enumerate(runs):
        tag = f" (pair {i + 1})" if len(runs) > 1 else ""
        out(f"{'monolithic (no ROS, no bag)' + tag:34s} {mono['wall_s']:9.1f} {n / mono['wall_s']:9.0f} "
            f"{us(mono['wall_s']):9.0f} {1.0:14.2f}")
        out(f"{'node set, one process' + tag:34s} {ns['wall_s']:9.1f} {n / ns['wall_s']:9.0f} {us(ns['wall_s']):9.0f} "
            f"{ns['wall_s'] / mono['wall_s']:14.2f}")
    ratios = [ns["wall_s"] / mono["wall_s"] for ns, mono in runs]
    if len(runs) > 1:
        out(f"  node set / monolithic pair by pair: median {statistics.median(ratios):.3f}, min {min(ratios):.3f}, "
            f"max {max(ratios):.3f}")
    out(f"  (node set including model build and start-up: {runs[0][0]['total_s']:.1f} s; monolithic model build "
        f"{runs[0][1]['build_s']:.1f} s)")
    m = len(runs)
    busy = {node: {k: sum(ns["busy"].get(node, {}).get(k, 0.0) for ns, _ in runs) / m for k in ("physics", "io")}
            for node in ("vehicle", "track_bridge", "contact", "logger")}
    mono_physics = {node: sum(mono["physics_s"].get(node, 0.0) for _, mono in runs) / m
                    for node in ("vehicle", "track_bridge", "contact")}
    ns_wall = sum(ns["wall_s"] for ns, _ in runs) / m
    head = "time per step, us" + (" (mean of pairs)" if m > 1 else "")
    out(f"{head:34s} {'physics':>9s} {'io':>9s} {'monolithic':>11s}")
    for node in ("vehicle", "track_bridge", "contact", "logger"):
        b = busy[node]
        mp = mono_physics.get(node)
        out(f"  {node:32s} {us(b['physics']):9.0f} {us(b['io']):9.0f} {'' if mp is None else f'{us(mp):11.0f}'}")
    booked = sum(b["physics"] + b["io"] for b in busy.values())
    out(f"  {'middleware, executor, clock (rest)':32s} {us(ns_wall - booked):9.0f}")
    ns0, mono0 = runs[0]
    return dict(scenario=sc.name, steps=n, node_set_wall_s=ns0["wall_s"], monolithic_wall_s=mono0["wall_s"],
                ratio=ratios[0], ratios=ratios, node_busy_s=busy, monolithic_physics_s=mono_physics,
                bag_mb=ns0["bag_mb"])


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

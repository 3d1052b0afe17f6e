"""``ttb bench study``: wall time of a paper scenario through the node set, against the monolithic runner in the
same run, with the time split per node.

Both runs build the same model and run the same steps; ``--pairs N`` runs them N times in turn and takes the
ratio pair by pair (this 2-core machine's speed drifts by 10-30 % between runs). The node set runs in one
process (the default layout of ``ttb run``, on the intra-process bus; ``--delivery dds`` or ``both`` times the
delivery through DDS) with the bag written and no Rerun stream. The monolithic runner times every subsystem call, so its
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


def _node_set_timed(sc, duration_s, domain_id, keep: str | None, delivery: str = "intra") -> dict:
    """One node-set run (one process, bag written, no Rerun): wall time, run.json, bag size."""
    tmp = Path(tempfile.mkdtemp(prefix="ttb-bench-study-"))
    try:
        run_dir = Path(keep) if keep else tmp / "run"
        t0 = time.perf_counter()
        r = run_node_set(sc, out=run_dir, processes="one", rerun="none", duration_s=duration_s, domain_id=domain_id,
                         delivery=delivery)
        total = time.perf_counter() - t0
        if not r.ok:
            raise RuntimeError(f"bench study: the node-set run aborted: {r.aborted}")
        doc = json.loads((r.out_dir / "run.json").read_text())
        bag_mb = sum(f.stat().st_size for f in r.out_dir.glob("*.mcap")) / 1e6
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dict(wall_s=r.wall_s, total_s=total, steps=r.steps_done, busy=doc["node_busy_s"], bag_mb=bag_mb)


DELIVERY_LABEL = {"intra": "node set, one process", "dds": "node set, one process, DDS"}


def bench_study(scenario_ref: str = "paper-new", duration_s: float | None = None, domain_id: int | None = None,
                out=print, keep: str | None = None, pairs: int = 1, deliveries=("intra",)) -> dict:
    """Node set (one process, bag written) then the monolithic runner, on the same scenario and steps; ``pairs``
    times in turn (node set, monolithic, node set, ...), the ratio taken pair by pair so that it holds when the
    machine's speed drifts. ``deliveries``: the node set's deliveries to time, each in every round before the
    monolithic run ("intra": the default, on the intra-process bus; "dds": every message through DDS). The time
    split is the mean over the pairs. A short warm-up of every run first."""
    import statistics

    if int(pairs) < 1:
        raise ValueError(f"pairs = {pairs!r}: expected an integer >= 1")
    deliveries = tuple(deliveries)
    bad = [d for d in deliveries if d not in DELIVERY_LABEL]
    if bad or not deliveries:
        raise ValueError(f"deliveries = {deliveries!r}: expected one or both of 'intra', 'dds'")
    sc = load_scenario(scenario_ref)
    # warm-up, not counted: both runners' code paths loaded (numba's cache, the type specialisations of read-only
    # message arrays) before either is timed, so neither pays for the other's first steps
    for d in deliveries:
        _node_set_timed(sc, WARMUP_S, domain_id, None, d)
    monolithic_timed(sc, WARMUP_S)
    rounds = []
    for i in range(int(pairs)):
        r = {d: _node_set_timed(sc, duration_s, domain_id, keep if i == 0 and d == deliveries[0] else None, d)
             for d in deliveries}
        r["mono"] = monolithic_timed(sc, duration_s)
        rounds.append(r)
    first = rounds[0][deliveries[0]]
    n, dt = first["steps"], sc.dt
    us = lambda s: 1e6 * s / n  # noqa: E731
    m = len(rounds)
    out(f"ttb bench study: scenario {sc.name}, {n} steps of {dt:g} s (sim {n * dt:.3f} s), one process, bag "
        f"{first['bag_mb']:.0f} MB" + (f", {m} pairs in turn" if m > 1 else ""))
    out(f"{'runner':38s} {'wall s':>9s} {'steps/s':>9s} {'us/step':>9s} {'vs monolithic':>14s}")
    for i, r in enumerate(rounds):
        tag = f" (pair {i + 1})" if m > 1 else ""
        mono = r["mono"]
        out(f"{'monolithic (no ROS, no bag)' + tag:38s} {mono['wall_s']:9.1f} {n / mono['wall_s']:9.0f} "
            f"{us(mono['wall_s']):9.0f} {1.0:14.2f}")
        for d in deliveries:
            ns = r[d]
            out(f"{DELIVERY_LABEL[d] + tag:38s} {ns['wall_s']:9.1f} {n / ns['wall_s']:9.0f} {us(ns['wall_s']):9.0f} "
                f"{ns['wall_s'] / mono['wall_s']:14.2f}")
    ratios = {d: [r[d]["wall_s"] / r["mono"]["wall_s"] for r in rounds] for d in deliveries}
    if m > 1:
        for d in deliveries:
            x = ratios[d]
            out(f"  {DELIVERY_LABEL[d]} / monolithic pair by pair: median {statistics.median(x):.3f}, "
                f"min {min(x):.3f}, max {max(x):.3f}")
    out(f"  (node set including model build and start-up: {first['total_s']:.1f} s; monolithic model build "
        f"{rounds[0]['mono']['build_s']:.1f} s)")
    mono_physics = {node: sum(r["mono"]["physics_s"].get(node, 0.0) for r in rounds) / m
                    for node in ("vehicle", "track_bridge", "contact")}
    busy_of = {}
    for d in deliveries:
        busy = {node: {k: sum(r[d]["busy"].get(node, {}).get(k, 0.0) for r in rounds) / m for k in ("physics", "io")}
                for node in ("vehicle", "track_bridge", "contact", "logger")}
        busy_of[d] = busy
        ns_wall = sum(r[d]["wall_s"] for r in rounds) / m
        head = "time per step, us" + (" (mean of pairs)" if m > 1 else "")
        out(f"{head:38s} {'physics':>9s} {'io':>9s} {'monolithic':>11s}" +
            (f"   [{DELIVERY_LABEL[d]}]" if len(deliveries) > 1 else ""))
        for node in ("vehicle", "track_bridge", "contact", "logger"):
            b = busy[node]
            mp = mono_physics.get(node)
            out(f"  {node:36s} {us(b['physics']):9.0f} {us(b['io']):9.0f} {'' if mp is None else f'{us(mp):11.0f}'}")
        booked = sum(b["physics"] + b["io"] for b in busy.values())
        out(f"  {'middleware, executor, clock (rest)':36s} {us(ns_wall - booked):9.0f}")
    d0 = deliveries[0]
    return dict(scenario=sc.name, steps=n, node_set_wall_s=first["wall_s"], monolithic_wall_s=rounds[0]["mono"]["wall_s"],
                ratio=ratios[d0][0], ratios=ratios[d0], ratios_by_delivery=ratios, node_busy_s=busy_of[d0],
                node_busy_s_by_delivery=busy_of, monolithic_physics_s=mono_physics, bag_mb=first["bag_mb"])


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

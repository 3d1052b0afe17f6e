"""The ``ttb`` command line: run, replay, bench, scenario.

Every subcommand that starts ROS nodes makes DDS discovery localhost-only and picks a run-specific
ROS_DOMAIN_ID before rclpy.init() (``ttb_nodes.env``). Errors in user input end with exit code 2 and one
message naming the file or key, the value and the expected form.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .env import ensure_local_discovery

ensure_local_discovery()


def _run(a) -> int:
    from ttb_core.analysis.summary import format_peaks, peak_table
    from ttb_core.scenario import load_scenario

    from .bag import read_recording
    from .launcher import run_node_set

    mode = a.rerun[0]
    target = a.rerun[1] if len(a.rerun) > 1 else None
    if mode not in ("none", "save", "spawn", "connect") or len(a.rerun) > 2 or (mode == "connect") != bool(target):
        raise UserError(f"--rerun {' '.join(a.rerun)}: expected one of none, save, spawn, or connect URL")
    scenario = load_scenario(a.scenario)
    if a.delivery == "intra" and a.processes != "one":
        raise UserError("--delivery intra: needs --processes one (the nodes of other processes are reached "
                        "through DDS); use --delivery dds")
    delivery = a.delivery or ("intra" if a.processes == "one" else "dds")
    print(f"ttb run: scenario {scenario.name} ({scenario.source}), processes: {a.processes}, delivery: {delivery}",
          file=sys.stderr)
    r = run_node_set(scenario, out=a.out, processes=a.processes, rerun=mode, rerun_target=target,
                     duration_s=a.duration, domain_id=a.domain_id, progress=not a.quiet, delivery=delivery)
    print(f"\nsteps        {r.steps_done} of {r.n_steps} (dt = {scenario.dt:g} s, sim time {r.steps_done * scenario.dt:.4f} s)")
    print(f"wall time    {r.wall_s:.2f} s ({r.steps_done / max(r.wall_s, 1e-9):.0f} steps/s, "
          f"real-time factor {r.steps_done * scenario.dt / max(r.wall_s, 1e-9):.3f})")
    print(f"ROS domain   {r.domain_id} (discovery: localhost only)")
    print(f"bag          {r.out_dir}")
    if r.rrd_path:
        print(f"rerun        {r.rrd_path}  (view: ttb replay {r.out_dir}, or rerun {r.rrd_path})")
    print("peaks:")
    from ttb_core.cosim.runner import T_EVENTS, T_FORCES, T_TRACK_MONITOR, T_VEHICLE_MONITOR

    # only the topics the peaks come from: decoding the states and patches too took half of the read
    topics = [T_FORCES, T_TRACK_MONITOR, T_VEHICLE_MONITOR, T_EVENTS]
    for line in format_peaks(peak_table(read_recording(r.out_dir, topics=topics))):
        print(line)
    if not r.ok:
        print(f"ttb run: ABORTED: {r.aborted}", file=sys.stderr)
        return 1
    return 0


def _analyse(a) -> int:
    """Running safety and ride comfort of a recorded bag, with the scenario saved beside it."""
    import json

    from ttb_core.analysis.safety import ride_comfort, running_safety
    from ttb_core.cosim.model import build_model
    from ttb_core.scenario import load_scenario

    from .bag import read_recording

    bag = Path(a.bag)
    if a.json and Path(a.json).exists():
        raise UserError(f"--json {a.json}: exists already; choose a new file name (nothing is overwritten)")
    scenario = load_scenario(bag / "scenario.yaml")
    model = build_model(scenario)
    rec = read_recording(bag)
    safety = running_safety(rec, model.vehicle.static_wheel_loads(), model.vehicle.speed_ms, model.dt)
    comfort = ride_comfort(rec, model.dt)
    n = len(rec.arrays()["/ttb/contact_forces"]["step"])
    print(f"ttb analyse: {bag} (scenario {scenario.name}, {n} steps, {n * model.dt:.3f} s)")
    print("running safety (2 m means, GB/T 5599-2019 style; maxima):")
    for k, v in safety.items():
        print(f"  {k:45s} {v if not isinstance(v, float) else round(v, 4)}")
    print("ride comfort (car body, unfiltered maxima; Sperling max over 5 s windows):")
    for car, row in comfort.items():
        print(f"  {car:6s} " + "  ".join(f"{k} {v:.3f}" for k, v in row.items()))
    if a.json:
        Path(a.json).write_text(json.dumps({"bag": str(bag), "scenario": scenario.name, "steps": n,
                                            "running_safety": safety, "ride_comfort": comfort}, indent=2))
    return 0


def _replay(a) -> int:
    from .replay import replay

    if a.save and Path(a.save).exists():
        raise UserError(f"--save {a.save}: exists already; choose a new file name (nothing is overwritten)")
    n = replay(a.bag, save=a.save)
    print(f"ttb replay: {n} samples from {a.bag}" + (f" written to {a.save}" if a.save else " sent to the viewer"))
    return 0


def _bench_lockstep(a) -> None:
    from .bench import bench_lockstep

    bench_lockstep(a.scenario, duration_s=a.duration or 0.5, repeats=a.repeats)


def _bench_vehicle(a) -> None:
    from .cli_vehicle import bench_vehicle

    bench_vehicle()


def _bench_bridge(a) -> None:
    from .cli_bridge import bench_bridge

    bench_bridge()


def _bench_contact(a) -> None:
    from .cli_contact import bench_contact

    bench_contact()


def _bench_track_bridge(a) -> None:
    from ttb_core.track.track_bridge import bench_track_bridge

    bench_track_bridge()


def _bench_study(a) -> None:
    from .bench_study import bench_study

    deliveries = {"intra": ("intra",), "dds": ("dds",), "both": ("intra", "dds")}[a.delivery]
    bench_study(a.scenario or "paper-new", duration_s=a.duration, domain_id=a.domain_id, pairs=a.pairs,
                deliveries=deliveries)


def _bench_convergence(a) -> None:
    from .bench_study import bench_convergence

    bench_convergence(a.scenario or "paper-new", duration_s=a.duration or 0.6)


def _bench_geometry(a) -> None:
    from ttb_core.geometry import bench_geometry

    bench_geometry()


# `ttb bench NAME`: each prints its own table, with its baseline measured in the same run
BENCHES = {"lockstep": _bench_lockstep, "geometry": _bench_geometry, "contact": _bench_contact,
           "vehicle": _bench_vehicle, "bridge": _bench_bridge, "track-bridge": _bench_track_bridge,
           "study": _bench_study, "convergence": _bench_convergence}

# modules that add their own subcommands with register(subparsers)
COMMAND_MODULES = ("cli_geometry", "cli_contact", "cli_vehicle", "cli_bridge", "cli_study")


def _bench(a) -> int:
    BENCHES[a.what](a)
    return 0


def _scenario(a) -> int:
    from ttb_core.scenario import builtin_scenarios, load_scenario

    if a.action == "list":
        for name in builtin_scenarios():
            sc = load_scenario(name)
            print(f"{name:20s} {sc.data['description']}")
        return 0
    if not a.name:
        raise UserError(f"ttb scenario {a.action}: needs a scenario name or file")
    sc = load_scenario(a.name)
    if a.action == "check":
        print(f"{sc.source}: valid")
    else:
        import yaml

        print(yaml.safe_dump(sc.data, default_flow_style=False, sort_keys=False), end="")
    return 0


class UserError(ValueError):
    """A command-line mistake (reported without a traceback)."""


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ttb", description="Train-track-bridge dynamic interaction, run as ROS 2 nodes.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scenario through the node set and record it")
    r.add_argument("scenario", nargs="?", default=None, help="built-in scenario name or YAML file (default: paper-new)")
    r.add_argument("--out", default=None, help="bag directory to create (default bags/<scenario>-<time>-<pid>)")
    r.add_argument("--processes", choices=("one", "per-node"), default="one")
    r.add_argument("--delivery", choices=("intra", "dds"), default=None,
                   help="one process: messages between its nodes on the intra-process bus (default) or through "
                        "DDS; subscribers in other processes always get them through DDS")
    r.add_argument("--rerun", nargs="+", default=["save"], metavar="MODE",
                   help="none | save (default: .rrd beside the bag) | spawn | connect URL")
    r.add_argument("--duration", type=float, default=None, metavar="SECONDS", help="override the scenario duration")
    r.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: one picked for this run)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(fn=_run)
    an = sub.add_parser("analyse", help="running safety and ride comfort of a recorded bag")
    an.add_argument("bag", help="bag directory written by ttb run (holds scenario.yaml)")
    an.add_argument("--json", default=None, metavar="OUT")
    an.set_defaults(fn=_analyse)
    rp = sub.add_parser("replay", help="open a bag in Rerun with the ttb layout (or convert it with --save)")
    rp.add_argument("bag", help="bag directory or .mcap file")
    rp.add_argument("--save", default=None, metavar="OUT.rrd", help="write an .rrd instead of opening a viewer")
    rp.set_defaults(fn=_replay)
    b = sub.add_parser("bench", help="benchmarks (ratios against a baseline measured in the same run)")
    b.add_argument("what", choices=tuple(BENCHES))
    b.add_argument("--scenario", default=None)
    b.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="sim time per run (lockstep: 0.5 s; study: the whole scenario)")
    b.add_argument("--domain-id", type=int, default=None, help="ROS domain of the node-set run (study)")
    b.add_argument("--repeats", type=int, default=3)
    b.add_argument("--pairs", type=int, default=1, help="study: node set and monolithic N times in turn, ratio pair "
                                                        "by pair")
    b.add_argument("--delivery", choices=("intra", "dds", "both"), default="intra",
                   help="study: the node set on the intra-process bus (default), through DDS, or both in every pair")
    b.set_defaults(fn=_bench)
    s = sub.add_parser("scenario", help="list, show or check scenarios")
    s.add_argument("action", choices=("list", "show", "check"))
    s.add_argument("name", nargs="?")
    s.set_defaults(fn=_scenario)
    import importlib

    for name in COMMAND_MODULES:
        importlib.import_module(f"{__package__}.{name}").register(sub)
    return p


def _is_user_error(e: BaseException) -> bool:
    """Errors ttb raises on purpose about its input (ValueError subclasses of ttb modules, file exists or
    missing); anything else is a bug and keeps its traceback."""
    if isinstance(e, (FileNotFoundError, FileExistsError)):
        return True
    return isinstance(e, ValueError) and type(e).__module__.startswith(("ttb_core", "ttb_nodes"))


def main(argv=None) -> int:
    a = parser().parse_args(argv)
    try:
        return a.fn(a)
    except Exception as e:
        if not _is_user_error(e):
            raise
        print(f"ttb: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ttb: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

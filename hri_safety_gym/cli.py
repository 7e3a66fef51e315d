"""Command line: ``hri-safety-gym list | evaluate`` (also ``python -m hri_safety_gym``)."""

from __future__ import annotations

import argparse
import sys
from datetime import datetime, timezone
from pathlib import Path

from hri_safety_gym.envs import ENV_IDS, SETUP_IDS, TEST_CASE_IDS

REPORT_COLUMNS = ("env", "seed", "completion_time_s", "placements_done", "task_progress",
                  "truncated", "contacts", "contacts_robot_moving", "peak_contact_force_n",
                  "contact_region", "min_distance_m", "max_ee_speed_mps", "realtime_factor")


def _expand_envs(spec: str) -> list[str]:
    """``"Setup1-8,TC1-6"`` or full ids -> env ids (errors list the valid ones)."""
    from hri_safety_gym.errors import UnknownNameError

    ids: list[str] = []
    for part in filter(None, (p.strip() for p in spec.split(","))):
        name = part.split("/")[-1].removesuffix("-v0")
        for prefix, pool in (("Setup", SETUP_IDS), ("TC", TEST_CASE_IDS)):
            if name.startswith(prefix) and "-" in name[len(prefix):]:
                lo, hi = name[len(prefix):].split("-")
                ids += [f"HRISafety/{prefix}{i}-v0" for i in range(int(lo), int(hi) + 1)]
                break
        else:
            ids.append(f"HRISafety/{name}-v0")
    for env_id in ids:
        if env_id not in ENV_IDS:
            raise UnknownNameError("env", env_id, ENV_IDS)
    return ids


def _cmd_list(_: argparse.Namespace) -> int:
    from hri_safety_gym.envs.base import HUMAN_BEHAVIOURS, SENSORS

    print("envs:   " + " ".join(ENV_IDS))
    print("methods: none")
    print("humans: " + " ".join(HUMAN_BEHAVIOURS))
    print("sensors: " + " ".join(SENSORS))
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from hri_safety_gym.baselines.runner import markdown_table, run_all

    env_ids = _expand_envs(args.envs)
    out = Path(args.out or Path("results") / datetime.now(timezone.utc).strftime("%Y%m%d-%H%M%S"))
    rows = run_all(env_ids, args.episodes, args.seed, out / "results.csv", human=args.human,
                   sensor=args.sensor)
    report = out / "report.md"
    report.write_text(
        "# hri-safety-gym evaluation\n\n"
        f"Method: none (scripted trajectory policy, no safety filter). Human: {args.human}. "
        f"Sensor: {args.sensor}. Episodes per env: {args.episodes}, first seed {args.seed}.\n\n"
        "Completion time is the simulated time at the episode's end (s); distances in m, forces "
        "in N, speeds in m/s. realtime_factor = simulated / wall-clock time.\n\n"
        + markdown_table(rows, REPORT_COLUMNS) + "\n")
    print(f"wrote {out / 'results.csv'} and {report}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hri-safety-gym`` command."""
    parser = argparse.ArgumentParser(prog="hri-safety-gym", description=__doc__)
    sub = parser.add_subparsers(dest="command")
    sub.add_parser("list", help="list env ids, methods, humans and sensors")
    ev = sub.add_parser("evaluate", help="run episodes and write results.csv and report.md")
    ev.add_argument("--envs", default="Setup1-8,TC1-6",
                    help="comma list of ids or ranges, e.g. Setup1-8,TC1-6 (default)")
    ev.add_argument("--episodes", type=int, default=1, help="episodes per env (default 1)")
    ev.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    ev.add_argument("--human", default="scripted", help="human behaviour (default scripted)")
    ev.add_argument("--sensor", default="suit", help="suit | depth (default suit)")
    ev.add_argument("--out", default=None, help="output folder (default results/<UTC time>)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    from hri_safety_gym.errors import HRISafetyError

    args = build_parser().parse_args(argv)
    command = args.command or "evaluate"
    if args.command is None:
        args = build_parser().parse_args(["evaluate", *(argv or [])])
    try:
        if args.episodes < 1 if command == "evaluate" else False:
            raise SystemExit("hri-safety-gym: --episodes must be >= 1")
        return {"list": _cmd_list, "evaluate": _cmd_evaluate}[command](args)
    except HRISafetyError as err:
        print(f"hri-safety-gym: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

"""Command line: ``hri-safety-gym list | evaluate`` (also ``python -m hri_safety_gym``).

``evaluate`` (the default command) runs episodes of the scripted policy with no safety method and
writes ``results.csv`` and ``report.md`` into a results folder.
"""

from __future__ import annotations

import argparse
import re
import sys
from datetime import datetime, timezone
from pathlib import Path

from hri_safety_gym.envs import ENV_IDS
from hri_safety_gym.errors import HRISafetyError, ParameterError, UnknownNameError

REPORT_COLUMNS = ("env", "seed", "completion_time_s", "placements_done", "task_progress",
                  "truncated", "contacts", "contacts_robot_moving", "peak_contact_force_n",
                  "contact_region", "min_distance_m", "max_ee_speed_mps", "realtime_factor")

_RANGE = re.compile(r"^(Setup|TC)(\d+)-(\d+)$")


def expand_envs(spec: str) -> list[str]:
    """``"Setup1-8,TC1-6"``, short names (``TC3``) or full ids -> env ids, in the given order.

    Raises:
        UnknownNameError: an id that is not registered (the message lists the valid ones).
    """
    ids: list[str] = []
    for part in filter(None, (p.strip() for p in spec.split(","))):
        name = part.split("/")[-1].removesuffix("-v0")
        match = _RANGE.match(name)
        if match:
            prefix, lo, hi = match.group(1), int(match.group(2)), int(match.group(3))
            ids += [f"HRISafety/{prefix}{i}-v0" for i in range(lo, hi + 1)]
        else:
            ids.append(f"HRISafety/{name}-v0")
    for env_id in ids:
        if env_id not in ENV_IDS:
            raise UnknownNameError("env", env_id, ENV_IDS)
    return ids


def _cmd_list(_: argparse.Namespace) -> int:
    from hri_safety_gym.envs.base import HUMAN_BEHAVIOURS, SENSORS

    print("envs:    " + " ".join(ENV_IDS))
    print("methods: none")
    print("humans:  " + " ".join(HUMAN_BEHAVIOURS))
    print("sensors: " + " ".join(SENSORS))
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from hri_safety_gym.baselines.runner import markdown_table, run_all

    if args.episodes < 1:
        raise ParameterError(f"--episodes must be >= 1, got {args.episodes}")
    env_ids = expand_envs(args.envs)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%d-%H%M%S")
    out = Path(args.out) if args.out else Path("results") / stamp
    rows = run_all(env_ids, args.episodes, args.seed, out / "results.csv", human=args.human,
                   sensor=args.sensor)
    report = out / "report.md"
    report.write_text(
        "# hri-safety-gym evaluation\n\n"
        f"Method: none (scripted trajectory policy, no safety filter). Human: {args.human}. "
        f"Sensor: {args.sensor}. Episodes per env: {args.episodes}, first seed {args.seed}.\n\n"
        "completion_time_s is the simulated time at the end of the episode (the task's "
        "completion time when it terminated); distances in m, forces in N, speeds in m/s; "
        "realtime_factor is simulated over wall-clock time.\n\n"
        + markdown_table(rows, REPORT_COLUMNS) + "\n")
    print(f"wrote {out / 'results.csv'} and {report}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hri-safety-gym`` command."""
    parser = argparse.ArgumentParser(prog="hri-safety-gym",
                                     description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command")
    sub.add_parser("list", help="list env ids, methods, humans and sensors")
    ev = sub.add_parser("evaluate", help="run episodes; write results.csv and report.md (default)")
    ev.add_argument("--envs", default="Setup1-8,TC1-6",
                    help="comma list of ids or ranges, e.g. Setup1-8,TC1-6 (default)")
    ev.add_argument("--episodes", type=int, default=1, help="episodes per env (default 1)")
    ev.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    ev.add_argument("--human", default="scripted", help="human behaviour (default scripted)")
    ev.add_argument("--sensor", default="suit", help="suit | depth (default suit)")
    ev.add_argument("--out", default=None, help="output folder (default results/<UTC time>)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (2 with one line on stderr for a bad argument)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv.insert(0, "evaluate")
    args = build_parser().parse_args(argv)
    try:
        return {"list": _cmd_list, "evaluate": _cmd_evaluate}[args.command](args)
    except HRISafetyError as err:
        print(f"hri-safety-gym: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

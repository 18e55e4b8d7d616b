"""The ``gaitlib`` command line: parses arguments, calls library functions, prints, sets exit codes.

Exit codes: 0 success, 1 a failure while doing the work (solver failure, failed check), 2 bad
input refused before any work was done.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from gaitlib import __version__
from gaitlib.errors import GaitlibError

EXIT_OK, EXIT_FAILURE, EXIT_USAGE = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and exit with code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _cmd_model_info(args: argparse.Namespace) -> int:
    from gaitlib.model.cassie import load_cassie, standing_configuration

    robot = load_cassie()
    d = robot.description
    print(f"model        {d.name}  ({robot.urdf_path})")
    print(f"source       {d.source}")
    print(
        f"DoF          {robot.nv} (6 floating base + {len(robot.joint_names)} joints), "
        f"nq = {robot.nq}"
    )
    print(f"actuators    {len(robot.actuator_names)}")
    print(f"mass         {robot.total_mass:.3f} kg")
    print("holonomic    " + ", ".join(["knee springs locked"] + [c.name for c in d.closures]))
    q = standing_configuration(robot)
    print(f"standing     pelvis height {q[2]:.4f} m (SRDF pose projected on the constraints)")
    print()
    print(
        f"{'joint':<18}{'lower [deg]':>12}{'upper [deg]':>12}{'torque [N·m]':>14}"
        f"{'gear':>7}{'armature':>10}"
    )
    actuators = {a.joint: a for a in d.actuators}
    for name in robot.joint_names:
        j = robot.joints[name]
        a = actuators.get(name)
        torque = f"{a.joint_torque_limit_Nm:.1f}" if a else "passive"
        gear = f"{a.gear_ratio:.0f}" if a else "-"
        arm = f"{a.armature_kgm2:.4f}" if a else "-"
        print(
            f"{name:<18}{math.degrees(j.lower):>12.1f}{math.degrees(j.upper):>12.1f}{torque:>14}{gear:>7}{arm:>10}"
        )
    return EXIT_OK


def _cmd_model_convert(args: argparse.Namespace) -> int:
    from gaitlib.model.convert import write_design_model

    urdf, toml = write_design_model(Path(args.out))
    print(f"wrote {urdf}\nwrote {toml}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="gaitlib", description="Gait libraries for underactuated bipeds (Cassie)."
    )
    parser.add_argument("--version", action="version", version=f"gaitlib {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    model = sub.add_parser("model", help="inspect or regenerate the robot model")
    model_sub = model.add_subparsers(dest="model_command", required=True, parser_class=_Parser)
    info = model_sub.add_parser("info", help="print DoF, actuators, mass and joint limits")
    info.set_defaults(func=_cmd_model_info)
    convert = model_sub.add_parser(
        "convert", help="regenerate cassie.urdf and cassie.toml from example-robot-data"
    )
    convert.add_argument(
        "--out", default="models/cassie", help="output folder (default: models/cassie)"
    )
    convert.set_defaults(func=_cmd_model_convert)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gaitlib`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except GaitlibError as err:
        print(f"gaitlib: error: {err}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print("gaitlib: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

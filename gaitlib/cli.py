"""The ``gaitlib`` command line: parses arguments, calls library functions, prints, sets exit codes.

Exit codes: 0 success, 1 a failure while doing the work (solver failure, failed check), 2 bad
input refused before any work was done.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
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
    from gaitlib.sim.mjcf import write_cassie_mjcf

    urdf, toml = write_design_model(Path(args.out))
    mjcf = write_cassie_mjcf(Path(args.out))
    print(f"wrote {urdf}\nwrote {toml}\nwrote {mjcf}")
    return EXIT_OK


def _cmd_generate(args: argparse.Namespace) -> int:
    from gaitlib.errors import ConfigError
    from gaitlib.optimization.spec import GaitSpec, SolverOptions

    try:
        spec = GaitSpec(
            incline_deg=args.incline,
            speed_mps=args.speed,
            step_duration_s=args.step_duration,
            nodes=args.nodes,
            solver=SolverOptions(print_level=0 if args.quiet else 5, max_iter=args.max_iter),
        )
    except ConfigError as err:
        print(f"gaitlib generate: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    warm_path = Path(args.warm_start) if args.warm_start else None
    if warm_path is not None and not warm_path.is_file():
        print(
            f"gaitlib generate: error: warm-start file {warm_path} does not exist", file=sys.stderr
        )
        return EXIT_USAGE

    from gaitlib.generation.records import (
        UnverifiedGaitError,
        export_gait,
        solution_from_record,
    )
    from gaitlib.library import GaitLibrary, default_gait_id
    from gaitlib.model.cassie import load_cassie
    from gaitlib.optimization.solve import optimize_gait

    robot = load_cassie()
    warm = None
    if warm_path is not None:
        library = GaitLibrary.open(warm_path)
        nearest = min(
            library.gaits.values(),
            key=lambda g: (
                abs(g.incline_deg - spec.incline_deg) / 10 + abs(g.speed_mps - spec.speed_mps)
            ),
        )
        warm = solution_from_record(nearest, robot)
        if not args.quiet:
            print(f"warm start from {nearest.gait_id} in {warm_path}")
    gait_id = args.gait_id or default_gait_id(spec.incline_deg, spec.speed_mps)
    out = Path(args.out) if args.out else Path("library") / f"{gait_id}.h5"
    started = time.perf_counter()
    solution = optimize_gait(spec, warm_start=warm, robot=robot)
    total_s = time.perf_counter() - started
    report = solution.verify()
    if not args.quiet or not report.passed:
        print(report.table())
    if not report.passed:
        raise UnverifiedGaitError(report)  # before any folder or file is created
    out.parent.mkdir(parents=True, exist_ok=True)
    export_gait(out, solution, report, gait_id=gait_id, provenance={"command": "gaitlib generate"})
    s = solution.stats
    print(
        f"gait {gait_id}: {s.status} in {total_s:.1f} s; final solve {s.iterations} iterations, "
        f"{s.wall_time_s:.1f} s ({s.setup_time_s:.1f} s set-up); worst verified dynamics residual "
        f"{report['dynamics_node'].value:.2e} N·m "
        f"(midpoints {report['dynamics_midpoint'].value:.2f}); "
        f"peak stance-ankle torque {solution.peak_stance_ankle_torque_Nm:.2f} N·m, "
        f"peak joint torque {solution.peak_joint_torque_Nm:.1f} N·m"
    )
    print(f"wrote {out}")
    return EXIT_OK


def _cmd_simulate(args: argparse.Namespace) -> int:
    scenario = Path(args.scenario)
    if not scenario.is_file():
        print(f"gaitlib simulate: error: scenario file {scenario} does not exist", file=sys.stderr)
        return EXIT_USAGE
    from gaitlib.sim import simulate

    metrics = simulate(
        scenario,
        library=args.library,
        mjcf=args.mjcf,
        controller=args.controller,
        out_dir=args.out,
        seed=args.seed,
        render=args.render,
    )
    fell = metrics.get("fell")
    print(f"{scenario.name}: {'FELL' if fell else 'no fall'}; results in {args.out}")
    keys = ("fall_time_s", "fall_reason", "distance_rel_surface_m", "mean_speed_error_mps")
    for key in (*keys, "steps_taken", "max_stance_ankle_torque_Nm", "real_time_factor"):
        if key in metrics:
            print(f"  {key} = {metrics[key]}")
    return EXIT_FAILURE if fell and args.fail_on_fall else EXIT_OK


def _cmd_build(args: argparse.Namespace) -> int:
    from gaitlib.generation.build import build_library

    if args.workers < 1:
        print("gaitlib build: error: --workers must be >= 1", file=sys.stderr)
        return EXIT_USAGE
    report = build_library(
        args.recipe,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        command="gaitlib build " + " ".join(sys.argv[2:]),
    )
    print(report.summary())
    return EXIT_OK if report.ok else EXIT_FAILURE


def _cmd_inspect(args: argparse.Namespace) -> int:
    from gaitlib.library.inspect import inspect_library

    print(inspect_library(args.file))
    return EXIT_OK


def _cmd_validate(args: argparse.Namespace) -> int:
    from gaitlib.library.inspect import validate_library

    ok, text = validate_library(args.file)
    print(text)
    return EXIT_OK if ok else EXIT_FAILURE


def _cmd_plot(args: argparse.Namespace) -> int:
    from gaitlib.library.plots import plot_library

    for path in plot_library(args.file, gait_id=args.gait, out_dir=args.out):
        print(f"wrote {path}")
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from gaitlib.library.exports import export_library

    print(f"wrote {export_library(args.file, format=args.format, out=args.out)}")
    return EXIT_OK


def _cmd_edit(args: argparse.Namespace) -> int:
    from gaitlib.library.manipulate import edit_gait

    out = edit_gait(
        args.file,
        args.gait,
        args.new_id,
        outputs=tuple(args.outputs),
        amount=args.amount,
        n_points=args.n_points,
        out=args.out,
    )
    print(f"wrote {out} (gait {args.new_id}, edited control points, not re-optimized)")
    return EXIT_OK


def _cmd_experiments(args: argparse.Namespace) -> int:
    from gaitlib.sim.experiments import run_experiments

    if args.workers < 1:
        print("gaitlib experiments: error: --workers must be >= 1", file=sys.stderr)
        return EXIT_USAGE

    rows = run_experiments(
        args.out,
        args.library,
        names=tuple(args.only) if args.only else None,
        seed=args.seed,
        pushes=args.pushes,
        workers=args.workers,
    )
    print(f"{sum(r.passed for r in rows)} of {len(rows)} pass; summary in {args.out}/summary.md")
    return EXIT_OK if all(r.passed for r in rows) else EXIT_FAILURE


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="gaitlib", description="Gait libraries for underactuated bipeds (Cassie)."
    )
    parser.add_argument("--version", action="version", version=f"gaitlib {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    gen = sub.add_parser(
        "generate", help="optimize one periodic gait and write it to a library file"
    )
    gen.add_argument(
        "--incline", type=_finite_float, default=0.0, help="incline [deg], 0..20 (default 0)"
    )
    gen.add_argument(
        "--speed", type=_finite_float, default=0.5, help="average speed [m/s] (default 0.5)"
    )
    gen.add_argument(
        "--step-duration", type=_finite_float, default=0.4, help="step duration [s] (default 0.4)"
    )
    gen.add_argument(
        "--nodes", type=int, default=10, help="collocation intervals per step (default 10)"
    )
    gen.add_argument("--max-iter", type=int, default=1000, help="IPOPT iteration limit")
    gen.add_argument(
        "--warm-start", metavar="FILE", help="library file whose nearest gait starts the solve"
    )
    gen.add_argument(
        "--out", metavar="FILE", help="library file to write (default library/<gait id>.h5)"
    )
    gen.add_argument(
        "--gait-id", help="id of the gait in the file (default from incline and speed)"
    )
    gen.add_argument("--quiet", action="store_true", help="no solver log, summary only")
    gen.set_defaults(func=_cmd_generate)

    build = sub.add_parser("build", help="build every gait of a recipe into one library file")
    build.add_argument("recipe", help="recipe TOML file (see recipes/ and docs/recipes.md)")
    build.add_argument("--out", help="library file (default library/<recipe name>.h5)")
    group = build.add_mutually_exclusive_group()
    group.add_argument("--workers", type=int, default=1, help="local Dask worker processes")
    group.add_argument("--scheduler", help="address of a running Dask scheduler, tcp://…")
    build.set_defaults(func=_cmd_build)

    inspect = sub.add_parser("inspect", help="table of the gaits in a library file")
    inspect.add_argument("file")
    inspect.set_defaults(func=_cmd_inspect)
    validate = sub.add_parser("validate", help="re-verify every gait from its stored samples")
    validate.add_argument("file")
    validate.set_defaults(func=_cmd_validate)
    plot = sub.add_parser("plot", help="PNG figures of a library's gaits")
    plot.add_argument("file")
    plot.add_argument("--gait", help="one gait id (default: all)")
    plot.add_argument("--out", default="plots", help="output folder (default plots)")
    plot.set_defaults(func=_cmd_plot)
    export = sub.add_parser("export", help="Bézier coefficients etc. for embedded controllers")
    export.add_argument("file")
    export.add_argument("--format", choices=("json", "mat", "c-header"), default="json")
    export.add_argument("--out", help="output file (default next to the library)")
    export.set_defaults(func=_cmd_export)
    edit = sub.add_parser("edit", help="move swing-foot control points into a new gait id")
    edit.add_argument("file")
    edit.add_argument("--gait", required=True, help="source gait id")
    edit.add_argument("--new-id", required=True, help="id of the edited gait")
    edit.add_argument("--outputs", nargs="+", default=["swing_foot_x"], help="output rows")
    edit.add_argument("--amount", type=_finite_float, default=0.5, help="0..1 (default 0.5)")
    edit.add_argument("--n-points", type=int, help="interior points to move (default all)")
    edit.add_argument("--out", help="file for the edited gait (default <new id>.h5 beside it)")
    edit.set_defaults(func=_cmd_edit)

    sim = sub.add_parser("simulate", help="run a MuJoCo scenario with a controller")
    sim.add_argument("scenario", help="scenario TOML file (see recipes/scenarios/)")
    sim.add_argument("--library", help="gait library file for the walking controller")
    sim.add_argument("--mjcf", help="your own Agility-style MJCF instead of gaitlib's model")
    sim.add_argument("--controller", default="standing", help="controller name (default standing)")
    sim.add_argument("--out", default="sim_out", help="output folder (default sim_out)")
    sim.add_argument("--seed", type=int, help="noise seed (default: the scenario's)")
    sim.add_argument("--render", action="store_true", help="also write video.mp4 if possible")
    sim.add_argument("--fail-on-fall", action="store_true", help="exit 1 if the robot falls")
    sim.set_defaults(func=_cmd_simulate)

    exp = sub.add_parser("experiments", help="the paper's scenarios with the walking controller")
    exp.add_argument("--library", default="library/walking.h5", help="gait library")
    exp.add_argument(
        "--workers", type=int, default=1, help="scenarios simulated at once (default 1)"
    )
    exp.add_argument("--out", default="docs/results", help="output folder (default docs/results)")
    exp.add_argument("--only", nargs="+", help="scenario names to run (default: all)")
    exp.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    exp.add_argument(
        "--pushes",
        action="store_true",
        help="also bisect the largest survived pelvis push per direction (slow: ~21 runs)",
    )
    exp.set_defaults(func=_cmd_experiments)

    model = sub.add_parser("model", help="inspect or regenerate the robot model")
    model_sub = model.add_subparsers(dest="model_command", required=True, parser_class=_Parser)
    info = model_sub.add_parser("info", help="print DoF, actuators, mass and joint limits")
    info.set_defaults(func=_cmd_model_info)
    convert = model_sub.add_parser(
        "convert",
        help="regenerate cassie.urdf, cassie.toml and cassie_mujoco.xml from example-robot-data",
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

"""The ``gaitlib`` command line: parses arguments, calls library functions, prints, sets exit codes.

Exit codes (one policy, in :func:`main`): 0 success; 2 an input refused before any work (one line
on stderr, nothing written); 1 a failure while doing the work (one line); 130 interrupted
(Ctrl-C, also inside IPOPT); 141 the reader of our output went away (a closed pipe, silent).
Every command checks all its inputs (files, names, ids, seeds, output places) first.

Scenarios, recipes and libraries are given as a shipped name (``gaitlib list …``) or a path.
``--out FILE`` always names a file, ``--out-dir DIR`` a folder; outputs go there or to a named
folder of the working directory, never into the installed package.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

from gaitlib import cli_checks as checks
from gaitlib import cli_parser
from gaitlib.cli_checks import RefusedInputError
from gaitlib.errors import GaitlibError
from gaitlib.resources import Kind, resolve, shipped

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED, EXIT_BROKEN_PIPE = 0, 1, 2, 130, 141


_RUN_DONE = re.compile(r"^\[\d+/\d+\] \S+ seed \d+: ")


class _CtrlC:
    """Remembers a Ctrl-C that a solver swallowed.

    CasADi catches the KeyboardInterrupt raised inside IPOPT and IPOPT returns
    ``NonIpopt_Exception_Thrown``, which reaches us as a solver failure; the handler below has
    run by then, so :func:`main` can report it as the interrupt it was.
    """

    pressed = False

    @classmethod
    def handler(cls, signum, frame) -> None:
        cls.pressed = True
        raise KeyboardInterrupt

    @classmethod
    def check(cls, *_args) -> None:
        """Stop between two solves of a build when a solve was interrupted."""
        if cls.pressed:
            raise KeyboardInterrupt


def _inputs(kind: Kind, name: str) -> Path:
    """A shipped name or path, refused (exit 2) when neither."""
    try:
        return resolve(kind, name)
    except GaitlibError as err:
        raise RefusedInputError(str(err)) from None


def _library(name: str):
    """Open a library (name or path) as an input check; returns (path, library)."""
    from gaitlib.library import GaitLibrary

    path = _inputs(Kind.LIBRARIES, name)
    try:
        return path, GaitLibrary.open(path)
    except GaitlibError as err:
        raise RefusedInputError(str(err)) from None


def _gait_in(library, gait_id: str | None, path: Path) -> None:
    if gait_id is not None and gait_id not in library:
        ids = ", ".join(library.gait_ids)
        raise RefusedInputError(f"--gait {gait_id!r} is not in {path}; it holds {ids}")


# --- commands ---------------------------------------------------------------------------------
def _cmd_list(args: argparse.Namespace) -> int:
    for name, path in shipped(args.kind).items():
        print(f"{name}\t{path}" if args.paths else name)
    return EXIT_OK


def _cmd_cache(args: argparse.Namespace) -> int:
    from gaitlib import cache

    root = cache.cache_root()
    if args.action == "clear":
        freed = cache.clear()
        print(f"cleared {root} ({freed / 1e6:.1f} MB)")
        return EXIT_OK
    kinds = cache.entries()
    print(f"cache {root}" + ("" if kinds else " (empty)"))
    for kind, (files, size) in kinds.items():
        print(f"  {kind:<18}{files:>6} files {size / 1e6:>9.1f} MB")
    return EXIT_OK


def _cmd_model_info(args: argparse.Namespace) -> int:
    from gaitlib.model.cassie import load_cassie, standing_configuration

    robot = load_cassie()
    d = robot.description
    print(f"model        {d.name}  ({robot.urdf_path})")
    print(f"source       {d.source}")
    joints = len(robot.joint_names)
    print(f"DoF          {robot.nv} (6 floating base + {joints} joints), nq = {robot.nq}")
    print(f"actuators    {len(robot.actuator_names)}")
    print(f"mass         {robot.total_mass:.3f} kg")
    print("holonomic    " + ", ".join(["knee springs locked"] + [c.name for c in d.closures]))
    q = standing_configuration(robot)
    print(f"standing     pelvis height {q[2]:.4f} m (SRDF pose projected on the constraints)")
    print()
    head = ("joint", "lower [deg]", "upper [deg]", "torque [N·m]", "gear", "armature [kg·m²]")
    print(f"{head[0]:<18}{head[1]:>12}{head[2]:>12}{head[3]:>14}{head[4]:>7}{head[5]:>18}")
    actuators = {a.joint: a for a in d.actuators}
    for name in robot.joint_names:
        j, a = robot.joints[name], actuators.get(name)
        torque = f"{a.joint_torque_limit_Nm:.1f}" if a else "passive"
        gear = f"{a.gear_ratio:.0f}" if a else "-"
        arm = f"{a.armature_kgm2:.4f}" if a else "-"
        lower, upper = math.degrees(j.lower), math.degrees(j.upper)
        print(f"{name:<18}{lower:>12.1f}{upper:>12.1f}{torque:>14}{gear:>7}{arm:>18}")
    return EXIT_OK


def _cmd_model_convert(args: argparse.Namespace) -> int:
    from gaitlib.model.folder import write_model_folder

    out = checks.output_dir(args.out_dir, "--out-dir")
    for path in write_model_folder(out):
        print(f"wrote {path}")
    return EXIT_OK


def _cmd_generate(args: argparse.Namespace) -> int:
    from gaitlib.errors import ConfigError
    from gaitlib.library import default_gait_id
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
        raise RefusedInputError(str(err)) from None
    warm_library = _library(args.warm_start) if args.warm_start else None
    gait_id = checks.gait_id(
        args.gait or default_gait_id(spec.incline_deg, spec.speed_mps), "--gait"
    )
    if args.out:
        out = checks.output_file(args.out, "--out")
    else:
        out = checks.output_file(
            Path("library") / f"{gait_id}.h5", "output", parent_must_exist=False
        )

    from gaitlib.generation.records import UnverifiedGaitError, export_gait, solution_from_record
    from gaitlib.model.cassie import load_cassie
    from gaitlib.optimization.solve import optimize_gait

    robot = load_cassie()
    warm = None
    if warm_library is not None:
        path, library = warm_library
        nearest = min(
            library.gaits.values(),
            key=lambda g: (
                abs(g.incline_deg - spec.incline_deg) / 10 + abs(g.speed_mps - spec.speed_mps)
            ),
        )
        warm = solution_from_record(nearest, robot)
        if not args.quiet:
            print(f"warm start from {nearest.gait_id} in {path}")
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


def _scenario(name: str):
    from gaitlib.sim.scenario import load_scenario

    path = _inputs(Kind.SCENARIOS, name)
    try:
        return load_scenario(path)
    except GaitlibError as err:
        raise RefusedInputError(str(err)) from None


def _cmd_simulate(args: argparse.Namespace) -> int:
    scenario = _scenario(args.scenario)
    controller = args.controller or ("walking" if args.library else "standing")
    library = None
    if controller == "walking":
        library, _ = _library(args.library or "walking")
    elif args.library:
        raise RefusedInputError(
            f"--controller {controller} takes no gait library; leave --library out"
        )
    mjcf = _mjcf_input(args.mjcf)
    out_dir = checks.output_dir(args.out_dir, "--out-dir")

    from gaitlib.progress import progress_enabled, simulation_bar, with_progress
    from gaitlib.sim.model import load_mujoco_model
    from gaitlib.sim.runner import make_controller, run_scenario

    try:
        cassie = load_mujoco_model(mjcf)
    except GaitlibError as err:
        raise RefusedInputError(str(err)) from None
    if not args.quiet:
        print(f"{scenario.name}: {scenario.duration_s:g} s with the {controller} controller")
    enabled = progress_enabled(args.quiet)
    with simulation_bar(scenario.duration_s, scenario.name, enabled=enabled) as bar:
        running = controller  # by name: the runner builds it (and records the name)
        if enabled:
            running = with_progress(make_controller(controller, cassie, library), controller, bar)
        metrics = run_scenario(
            scenario,
            running,
            out_dir,
            args.seed,
            cassie=cassie,
            library=library,
            render=args.render,
        )
    fell = metrics.get("fell")
    print(f"{scenario.name}: {'FELL' if fell else 'no fall'}; results in {out_dir}")
    keys = ("fall_time_s", "fall_reason", "distance_rel_surface_m", "mean_speed_error_mps")
    for key in (*keys, "steps_taken", "max_stance_ankle_torque_Nm", "real_time_factor"):
        if key in metrics and not args.quiet:
            print(f"  {key} = {metrics[key]}")
    return EXIT_FAILURE if fell and args.fail_on_fall else EXIT_OK


def _cmd_build(args: argparse.Namespace) -> int:
    # The build pipeline's imports, in one place (gaitlib.generation).
    from gaitlib.generation.build import build_library
    from gaitlib.generation.recipe import load_recipe

    path = _inputs(Kind.RECIPES, args.recipe)
    checks.recipe_size(path)
    try:
        recipe = load_recipe(path)
    except GaitlibError as err:
        raise RefusedInputError(str(err)) from None
    if args.out:
        out = checks.output_file(args.out, "--out")
    else:
        out = checks.output_file(
            Path("library") / f"{recipe.name}.h5", "output", parent_must_exist=False
        )
    if out.exists():
        _library(str(out))  # an existing output must be a library to update
    scheduler = checks.scheduler_address(args.scheduler) if args.scheduler else None
    report = build_library(
        path,
        out,
        workers=args.workers,
        scheduler=scheduler,
        log=None if args.quiet else print,
        progress=_CtrlC.check,
        command="gaitlib build " + " ".join(sys.argv[2:]),
    )
    print(report.summary())
    return EXIT_OK if report.ok else EXIT_FAILURE


def _cmd_inspect(args: argparse.Namespace) -> int:
    from gaitlib.library.inspect import inspect_library

    path, _ = _library(args.library)
    print(inspect_library(path))
    return EXIT_OK


def _cmd_validate(args: argparse.Namespace) -> int:
    from gaitlib.library.inspect import validate_library

    path, _ = _library(args.library)
    ok, text = validate_library(path)
    print(text if not args.quiet or not ok else f"{path}: every gait passes")
    return EXIT_OK if ok else EXIT_FAILURE


def _cmd_refresh_alip(args: argparse.Namespace) -> int:
    from gaitlib.generation.records import refresh_alip_extras
    from gaitlib.model.cassie import load_cassie

    path, _ = _library(args.library)
    print(f"{path}: {refresh_alip_extras(path, load_cassie())} gaits refreshed")
    return EXIT_OK


def _cmd_plot(args: argparse.Namespace) -> int:
    from gaitlib.library.plots import plot_library

    path, library = _library(args.library)
    _gait_in(library, args.gait, path)
    out_dir = checks.output_dir(args.out_dir, "--out-dir")
    for written in plot_library(path, gait_id=args.gait, out_dir=out_dir):
        print(f"wrote {written}")
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from gaitlib.library.exports import ExportFormat, export_library

    path, _ = _library(args.library)
    default = Path(path.stem).with_suffix(ExportFormat(args.format).suffix)  # in the cwd
    out = checks.output_file(args.out or default, "--out")
    print(f"wrote {export_library(path, format=args.format, out=out)}")
    return EXIT_OK


def _cmd_edit(args: argparse.Namespace) -> int:
    from gaitlib.library.manipulate import edit_gait, edited_record

    path, library = _library(args.library)
    _gait_in(library, args.gait, path)
    checks.gait_id(args.new_id, "--new-id")
    out = checks.output_file(args.out or f"{args.new_id}.h5", "--out")  # default: in the cwd
    if out.resolve() == path.resolve():
        raise RefusedInputError(
            f"--out {out} is the source library; write the edit to another file"
        )
    try:  # checks the outputs, amount and n_points; writes nothing
        names = library.model.output_names
        edited_record(
            library.gait(args.gait), names, args.new_id, args.outputs, args.amount, args.n_points
        )
    except GaitlibError as err:
        raise RefusedInputError(str(err)) from None
    written = edit_gait(
        path,
        args.gait,
        args.new_id,
        outputs=tuple(args.outputs),
        amount=args.amount,
        n_points=args.n_points,
        out=out,
    )
    print(f"wrote {written} (gait {args.new_id}, edited control points, not re-optimized)")
    return EXIT_OK


def _cmd_experiments(args: argparse.Namespace) -> int:
    from gaitlib.sim.experiments import PAPER_EXPERIMENTS

    known = [e.name for e in PAPER_EXPERIMENTS]
    unknown = [name for name in args.only or () if name not in known]
    if unknown:
        raise RefusedInputError(
            f"--only: unknown experiment {', '.join(unknown)}; choose from {', '.join(known)}"
        )
    seeds = checks.seeds_count(args.seeds)
    library, _ = _library(args.library)
    mjcf = _mjcf_input(args.mjcf)
    scenario_dir = _experiment_scenarios(args.scenarios, args.only)
    perturbations = checks.perturbation_ranges(args.perturbations) if seeds > 1 else None
    scheduler = checks.scheduler_address(args.scheduler) if args.scheduler else None
    workers = args.workers or os.cpu_count() or 1
    out_dir = checks.output_dir(args.out_dir, "--out-dir")

    from gaitlib.progress import ScenarioProgress, progress_enabled
    from gaitlib.sim.experiments import run_experiments

    rows_chosen = len(set(args.only)) if args.only else len(known)
    enabled = progress_enabled(args.quiet)
    with ScenarioProgress(rows_chosen * seeds, enabled=enabled, desc="runs", unit="run") as bar:

        def log(line: str) -> None:
            if not args.quiet:
                bar.write(line)
            if _RUN_DONE.match(line):  # "[3/40] paper/walkway_0.5mps seed 2: pass"
                bar.done(line.split("] ", 1)[-1])

        rows = run_experiments(
            out_dir,
            library,
            names=tuple(args.only) if args.only else None,
            seed=args.seed,
            seeds=seeds,
            perturbations=perturbations,
            pushes=args.pushes,
            workers=workers,
            scheduler=scheduler,
            mjcf=mjcf,
            scenario_dir=scenario_dir,
            log=log,
        )
    text = f"{sum(r.passed for r in rows)} of {len(rows)} pass"
    if seeds > 1:
        reach = sum(r.meets_required_rate for r in rows)
        text += f" (seed 0); {reach} of {len(rows)} reach a 95 % success rate over {seeds} seeds"
    print(f"{text}; summary in {out_dir}/summary.md")
    return EXIT_OK if all(r.meets_required_rate for r in rows) else EXIT_FAILURE


def _mjcf_input(mjcf: str | None) -> Path | None:
    """``--mjcf``: a file that loads as an Agility-style Cassie (refused before any work)."""
    if mjcf is None:
        return None
    path = checks.input_file(mjcf, "--mjcf").resolve()
    import contextlib
    import tempfile

    from gaitlib.sim.model import load_mujoco_model

    # MuJoCo writes MUJOCO_LOG.TXT into the working directory when a file does not parse.
    with tempfile.TemporaryDirectory() as scratch, contextlib.chdir(scratch):
        try:
            load_mujoco_model(path)
        except GaitlibError as err:
            raise RefusedInputError(f"--mjcf: {err}") from None
    return path


def _experiment_scenarios(folder: str | None, only) -> Path | None:
    """``--scenarios DIR``: a folder holding every chosen row's scenario file."""
    if folder is None:
        return None
    from gaitlib.sim.experiments import PAPER_EXPERIMENTS

    path = Path(folder)
    if not path.is_dir():
        raise RefusedInputError(f"--scenarios: {path} is not a folder")
    rows = [e for e in PAPER_EXPERIMENTS if not only or e.name in only]
    missing = [f"{e.scenario}.toml" for e in rows if not (path / f"{e.scenario}.toml").is_file()]
    if missing:
        raise RefusedInputError(f"--scenarios: {path} lacks {', '.join(missing[:5])}")
    return path


def build_parser() -> argparse.ArgumentParser:
    """The ``gaitlib`` argument parser (:mod:`gaitlib.cli_parser`) bound to these commands."""
    return cli_parser.build_parser(sys.modules[__name__])


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gaitlib`` console script (the exit-code policy of the module doc)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _CtrlC.handler)
    _CtrlC.pressed = False
    command = " ".join(filter(None, (args.command, getattr(args, "model_command", None))))
    try:
        return args.func(args)
    except RefusedInputError as err:
        print(f"gaitlib {command}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("gaitlib: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader is gone: say nothing, and keep the interpreter's final flush quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except (GaitlibError, OSError) as err:
        if _CtrlC.pressed:  # a solver failure that was the user's Ctrl-C
            print("gaitlib: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        print(f"gaitlib {command}: error: {err}", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

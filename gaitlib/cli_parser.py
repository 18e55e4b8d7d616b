"""The ``gaitlib`` argument parser: every sub-command with a description, examples and defaults.

One meaning per flag across commands: ``--gait ID`` a gait id, ``--out FILE`` a file,
``--out-dir DIR`` a folder, ``--quiet`` no progress or solver log, ``--library`` a gait library
(shipped name or path). Parse errors are one line and exit with code 2.
"""

from __future__ import annotations

import argparse
import math
from types import ModuleType

from gaitlib import __version__

EXIT_USAGE = 2
CONTROLLERS = ("standing", "walking")  # gaitlib.sim.runner.CONTROLLERS (tested to agree)
LIST_KINDS = ("scenarios", "recipes", "libraries")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Description and examples kept as written; a default shown when there is one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        shown = action.default not in (None, False, argparse.SUPPRESS) and "default" not in text
        return f"{text} (default: %(default)s)" if shown else text


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and exit with code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def finite_float(text: str) -> float:
    """A finite number (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def fraction(text: str) -> float:
    """A number in [0, 1] (argparse type)."""
    value = finite_float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"{value:g} is outside [0, 1]")
    return value


def integer_from(low: int):
    """An integer >= ``low`` (argparse type factory)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{value} is below {low}")
        return value

    parse.__name__ = f"integer >= {low}"
    return parse


def _sub(sub, name: str, func, summary: str, description: str, examples: str):
    parser = sub.add_parser(
        name,
        help=summary,
        description=f"{summary[0].upper()}{summary[1:]}.\n\n{description}",
        epilog="examples:\n" + "\n".join("  " + line for line in examples.strip().splitlines()),
        formatter_class=_Formatter,
    )
    parser.set_defaults(func=func)
    return parser


def _quiet(parser) -> None:
    parser.add_argument("--quiet", action="store_true", help="no progress, logs or details")


def _library_arg(parser) -> None:
    parser.add_argument(
        "library", help="gait library: shipped name (gaitlib list libraries) or file"
    )


def build_parser(commands: ModuleType) -> argparse.ArgumentParser:
    """The parser; ``commands`` holds the ``_cmd_*`` functions (:mod:`gaitlib.cli`)."""
    c = commands
    parser = _Parser(
        prog="gaitlib",
        description="Gait libraries for underactuated bipeds (Cassie). Exit codes: 0 ok, 1 a "
        "failure during the work, 2 input refused before any work, 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"gaitlib {__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, parser_class=_Parser, metavar="COMMAND"
    )

    p = _sub(sub, "list", c._cmd_list, "list the shipped scenarios, recipes or libraries",
             "Shipped files can be given by these names wherever a file is expected.",
             "gaitlib list scenarios\ngaitlib list libraries --paths")  # fmt: skip
    p.add_argument("kind", choices=LIST_KINDS, help="what to list")
    p.add_argument("--paths", action="store_true", help="also print where each file is")

    p = _sub(sub, "cache", c._cmd_cache, "show or clear the user cache (compiled kernels, tables)",
             "What gaitlib rebuilds when it is missing: the controller's compiled kernels and the\n"
             "foot-placement tables of interpolated gaits ($GAITLIB_CACHE_DIR, else\n"
             "$XDG_CACHE_HOME/gaitlib, else ~/.cache/gaitlib). Clearing it is always safe.",
             "gaitlib cache info\ngaitlib cache clear")  # fmt: skip
    p.add_argument("action", choices=("info", "clear"), help="what to do")

    p = _sub(sub, "generate", c._cmd_generate,
             "optimize one periodic gait and write it to a library file",
             "IPOPT's log is shown unless --quiet; only a gait that passes the independent\n"
             "verification is written. All inputs are checked before the solve.",
             "gaitlib generate --incline 8 --speed 0.5\n"
             "gaitlib generate --incline 15 --warm-start paper --out incline15.h5")  # fmt: skip
    p.add_argument("--incline", type=finite_float, default=0.0, help="incline [deg], 0..20")
    p.add_argument("--speed", type=finite_float, default=0.5, help="average speed [m/s]")
    p.add_argument("--step-duration", type=finite_float, default=0.4, help="step duration [s]")
    p.add_argument("--nodes", type=integer_from(1), default=10, help="collocation intervals/step")
    p.add_argument("--max-iter", type=integer_from(1), default=1000, help="IPOPT iteration limit")
    p.add_argument("--warm-start", metavar="LIBRARY", help="library whose nearest gait starts it")
    p.add_argument("--out", metavar="FILE", help="library file (default library/<gait id>.h5)")
    p.add_argument("--gait", metavar="ID", help="gait id in the file (default from incline, speed)")
    _quiet(p)

    p = _sub(sub, "build", c._cmd_build, "build every gait of a recipe into one library file",
             "Resumable: gaits already in the file with the same settings are kept.\n"
             "Recipes: docs/recipes.md.",
             "gaitlib build paper --out paper.h5\ngaitlib build grid_5x5 --workers 2\n"
             "gaitlib build my_recipe.toml --scheduler tcp://10.0.0.5:8786")  # fmt: skip
    p.add_argument("recipe", help="recipe: shipped name (gaitlib list recipes) or TOML file")
    p.add_argument("--out", metavar="FILE", help="library file (default library/<recipe>.h5)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--workers", type=integer_from(1), default=1, help="local Dask workers")
    group.add_argument("--scheduler", metavar="URL", help="running Dask scheduler, tcp://HOST:PORT")
    _quiet(p)

    p = _sub(sub, "inspect", c._cmd_inspect, "print a table of the gaits in a library",
             "One row per gait: point, step time, peak stance-ankle torque, verification, solve.",
             "gaitlib inspect walking\ngaitlib inspect my_library.h5")  # fmt: skip
    _library_arg(p)

    p = _sub(sub, "validate", c._cmd_validate, "re-verify every gait from its stored samples",
             "Recomputes the dynamics independently of the optimizer; exit 1 if a gait fails.",
             "gaitlib validate paper")  # fmt: skip
    _library_arg(p)
    _quiet(p)

    p = _sub(sub, "refresh-alip", c._cmd_refresh_alip,
             "recompute a library's nominal ALIP extras about the current pivot",
             "Derived data only (the gaits are not re-optimized); the file is rewritten in place,\n"
             "atomically. For libraries written before the toe-axis pivot (docs/alip.md).",
             "gaitlib refresh-alip my_library.h5")  # fmt: skip
    _library_arg(p)

    p = _sub(sub, "plot", c._cmd_plot, "write PNG figures of a library's gaits",
             "Figures per gait: joints, outputs, torques, grf, ankle (<DIR>/<gait>_<figure>.png).",
             "gaitlib plot paper --out-dir plots\n"
             "gaitlib plot walking --gait incline_00.0deg_speed_0.50mps")  # fmt: skip
    _library_arg(p)
    p.add_argument("--gait", metavar="ID", help="one gait id (default: all)")
    p.add_argument("--out-dir", metavar="DIR", default="plots", help="output folder")

    p = _sub(sub, "export", c._cmd_export, "export Bézier coefficients for embedded controllers",
             "Formats: JSON, MATLAB .mat, a C header (docs/exports.md).",
             "gaitlib export paper --format c-header --out paper.h")  # fmt: skip
    _library_arg(p)
    p.add_argument("--format", choices=("json", "mat", "c-header"), default="json", help="format")
    p.add_argument("--out", metavar="FILE", help="file (default <library name>.<ext> here)")

    p = _sub(sub, "edit", c._cmd_edit, "move swing-foot control points into a new gait",
             "The edited gait is not re-optimized and is marked unverified.",
             "gaitlib edit paper --gait incline_00.0deg_speed_0.50mps --new-id stairs")  # fmt: skip
    _library_arg(p)
    p.add_argument("--gait", metavar="ID", required=True, help="source gait id")
    p.add_argument("--new-id", metavar="ID", required=True, help="id of the edited gait")
    p.add_argument("--outputs", nargs="+", default=["swing_foot_x"], help="output rows to edit")
    p.add_argument("--amount", type=fraction, default=0.5, help="pull towards the first, 0..1")
    p.add_argument("--n-points", type=integer_from(0), help="interior points (default all)")
    p.add_argument("--out", metavar="FILE", help="file for the edit (default <new id>.h5 here)")

    p = _sub(sub, "simulate", c._cmd_simulate, "run a MuJoCo scenario with a controller",
             "Writes metrics.json, timeseries.csv and plots into --out-dir. Progress (simulated\n"
             "time, steps, real-time factor) is shown on a terminal. Scenarios: docs/scenarios.md.",
             "gaitlib simulate standing_flat --out-dir sim\n"
             "gaitlib simulate treadmill_flat_0.5mps --library walking --out-dir walk")  # fmt: skip
    p.add_argument("scenario", help="scenario: shipped name (gaitlib list scenarios) or TOML file")
    p.add_argument("--library", help="gait library for the walking controller (default walking)")
    p.add_argument("--mjcf", metavar="FILE", help="your own Agility-style MJCF instead of ours")
    p.add_argument("--controller", choices=CONTROLLERS,
                   help="default: walking with --library, else standing")  # fmt: skip
    p.add_argument("--out-dir", metavar="DIR", default="sim_out", help="output folder")
    p.add_argument("--seed", type=integer_from(0), help="noise seed (default: the scenario's)")
    p.add_argument("--render", action="store_true", help="also write video.mp4 if possible")
    p.add_argument("--fail-on-fall", action="store_true", help="exit 1 if the robot falls")
    _quiet(p)

    p = _sub(sub, "experiments", c._cmd_experiments,
             "run the paper's scenarios with the walking controller",
             "One folder per scenario and summary.md / summary.json in --out-dir. With --seeds N\n"
             "each row runs N times: seed 0 nominal, seeds 1..N-1 perturbed by draws from\n"
             "--perturbations (docs/simulation.md, \"Monte Carlo\"); finished runs are kept and\n"
             "skipped when the command is run again. More than one worker runs on Dask.",
             "gaitlib experiments --only walkway_0.5mps --out-dir results\n"
             "gaitlib experiments --only treadmill_flat_0.5mps --mjcf my_cassie.xml\n"
             "gaitlib experiments --seeds 20 --workers 2 --out-dir results\n"
             "gaitlib experiments --seeds 20 --scheduler tcp://10.0.0.5:8786\n"
             "gaitlib experiments --workers 2 --pushes")  # fmt: skip
    p.add_argument("--library", default="walking", help="gait library (shipped name or file)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--workers", type=integer_from(1),
                       help="runs at once: 1 in this process, more on a local Dask cluster "
                       "(default: the number of cores)")  # fmt: skip
    group.add_argument("--scheduler", metavar="URL", help="running Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--out-dir", metavar="DIR", default="experiments_out", help="output folder")
    p.add_argument("--only", nargs="+", metavar="NAME", help="scenario names (default: all)")
    p.add_argument("--seed", type=integer_from(0), default=0, help="noise seed of the nominal runs")
    p.add_argument("--seeds", type=integer_from(1), default=1,
                   help="runs per row: seed 0 nominal, the others perturbed")  # fmt: skip
    p.add_argument("--perturbations", metavar="FILE",
                   help="ranges of the draws (default: shipped perturbations.toml)")  # fmt: skip
    p.add_argument("--pushes", action="store_true", help="also bisect the largest survived push")
    p.add_argument("--mjcf", metavar="FILE", help="your own Agility-style MJCF instead of ours")
    p.add_argument("--scenarios", metavar="DIR",
                   help="read the rows' scenario files from DIR (same names) instead of the "
                   "shipped ones")  # fmt: skip
    _quiet(p)

    model = sub.add_parser("model", help="inspect or regenerate the robot model",
                           description="Inspect or regenerate the robot model folder.")  # fmt: skip
    model_sub = model.add_subparsers(dest="model_command", required=True, parser_class=_Parser)
    p = _sub(model_sub, "info", c._cmd_model_info, "print DoF, actuators, mass and joint limits",
             "Reads the installed model folder.", "gaitlib model info")  # fmt: skip
    p = _sub(model_sub, "convert", c._cmd_model_convert,
             "regenerate the model folder from example-robot-data",
             "Writes cassie.urdf, cassie.toml, cassie_mujoco.xml and its meshes in assets/\n"
             "(what each is and every modification: models/cassie/README.md).",
             "gaitlib model convert --out-dir models/cassie")  # fmt: skip
    p.add_argument("--out-dir", metavar="DIR", default="models/cassie", help="output folder")
    return parser

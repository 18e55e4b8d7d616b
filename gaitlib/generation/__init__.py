"""Building gait libraries: recipes, warm-start chains, the solver back end, Dask, reports.

The stage between the optimizer and the file format (``optimization → generation → library``):
it turns solutions into library records and writes them, and neither of the other two imports
it. Modules, in the order a build uses them:

* :mod:`~gaitlib.generation.recipe`: TOML recipes, checked completely before anything is solved.
* :mod:`~gaitlib.generation.chains`: the visiting order of the gaits and their warm-start chains.
* :mod:`~gaitlib.generation.tasks`: one gait to solve and what became of it (picklable).
* :mod:`~gaitlib.generation.backend`: the solver back end, the one place that calls the optimizer.
* :mod:`~gaitlib.generation.runner`, :mod:`~gaitlib.generation.dask`: running the chains in this
  process or on Dask (a local cluster or ``--scheduler ADDR``).
* :mod:`~gaitlib.generation.records`: solution → library record (and back, for warm starts).
* :mod:`~gaitlib.generation.report`: progress lines and the build report.
* :mod:`~gaitlib.generation.build`: :func:`build_library`, the client that plans and writes.

Importing this package loads neither CasADi, Pinocchio nor Dask; :mod:`.records` (Pinocchio) and
the back end's solves load them when used.
"""

from gaitlib.generation.backend import GaitBackend, OptimizerBackend, failure_reason
from gaitlib.generation.build import build_library, build_lock_path, kept_from_file
from gaitlib.generation.chains import order_points, point_distance, split_chains
from gaitlib.generation.errors import UnverifiedGaitError
from gaitlib.generation.recipe import Recipe, RecipeError, RecipeGait, load_recipe, parse_recipe
from gaitlib.generation.report import BuildProgress, BuildReport
from gaitlib.generation.runner import run_chain, run_gait
from gaitlib.generation.tasks import GaitOutcome, GaitTask

__all__ = [
    "BuildProgress",
    "BuildReport",
    "GaitBackend",
    "GaitOutcome",
    "GaitTask",
    "OptimizerBackend",
    "Recipe",
    "RecipeError",
    "RecipeGait",
    "UnverifiedGaitError",
    "build_library",
    "build_lock_path",
    "failure_reason",
    "kept_from_file",
    "load_recipe",
    "order_points",
    "parse_recipe",
    "point_distance",
    "run_chain",
    "run_gait",
    "split_chains",
]

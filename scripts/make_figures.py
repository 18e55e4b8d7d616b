"""Regenerate ``docs/figures/*.png`` from a gait library with the notebooks' functions.

Usage (from the repository root)::

    PYTHONPATH=. python scripts/make_figures.py [--library library/paper.h5] [--out docs/figures]

The library defaults to the shipped ``library/paper.h5``
(:func:`gaitlib.alip.library_path.find_library`). The figures are those of
``notebooks/01_frost_vs_alip.ipynb``, ``02_bezier_curves.ipynb`` and
``03_foot_placement_and_mpc.ipynb``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from gaitlib.alip import (
    AnkleTorqueMPC,
    LateralFootPlacement,
    MPCConfig,
    build_placement_table,
)
from gaitlib.alip.compare import compare_gait, format_rms_table
from gaitlib.alip.figures import (
    bezier_order5_figure,
    foot_placement_figure,
    frost_vs_alip_figure,
    hold_start_figure,
    impact_map_figure,
    mpc_responses_figure,
    save_figure,
)
from gaitlib.alip.gait_samples import nominal_steps
from gaitlib.alip.impact_check import format_impact_table, impact_checks
from gaitlib.alip.library_path import find_library
from gaitlib.alip.responses import alip_consistent, mpc_response, placement_sweep
from gaitlib.bezier import hold_start
from gaitlib.library import GaitLibrary, default_gait_id
from gaitlib.model.cassie import load_cassie

REPO = Path(__file__).resolve().parents[1]
HOLD_AMOUNT = 0.6
PERTURBATIONS_L = (-4.0, -2.0, 2.0, 4.0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", type=Path, default=None, help="gait library (.h5)")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "figures", help="output folder")
    parser.add_argument("--gait", default=default_gait_id(0.0, 0.5), help="gait for 02 and 03")
    args = parser.parse_args(argv)

    path = find_library(args.library)
    library = GaitLibrary.open(path)
    robot = load_cassie()
    gait = library.gaits.get(args.gait) or next(iter(library.gaits.values()))
    print(f"library {path}: {', '.join(library.gait_ids)}; gait for 02/03: {gait.gait_id}")
    written = []

    comparisons = [compare_gait(g, robot) for g in library.gaits.values()]
    for comparison in comparisons:
        figure = frost_vs_alip_figure(comparison)
        written.append(save_figure(figure, args.out / f"01_frost_vs_alip_{comparison.gait_id}.png"))
    print(format_rms_table(comparisons))
    checks = [c for g in library.gaits.values() for c in impact_checks(g, robot)]
    written.append(save_figure(impact_map_figure(checks), args.out / "01_impact_map.png"))
    print(format_impact_table(checks))

    written.append(save_figure(bezier_order5_figure(), args.out / "02_bezier_order5.png"))
    domain = gait.domains[0]
    alpha = np.asarray(domain.alpha)
    names = list(library.model.output_names)
    swing_x, swing_z = names.index("swing_foot_x"), names.index("swing_foot_z")
    held = hold_start(alpha, swing_x, HOLD_AMOUNT)
    t = np.asarray(domain.t)
    s = (t - t[0]) / (t[-1] - t[0])
    samples = (s, np.asarray(domain.extras["outputs"])[:, swing_x])
    figure = hold_start_figure(
        alpha[swing_x],
        held[swing_x],
        alpha[swing_z],
        amount=HOLD_AMOUNT,
        samples=samples,
        context=f"{gait.gait_id}, {domain.stance.value} stance",
    )
    written.append(save_figure(figure, args.out / "02_hold_start_swing_foot_x.png"))

    sagittal, lateral = (alip_consistent(step) for step in nominal_steps(gait, robot, 0))
    placement = LateralFootPlacement(lateral)
    table = build_placement_table(placement)
    T = lateral.step_duration_s
    sweep = placement_sweep(
        placement, table, T * np.array([0.75, 0.5, 0.25, 0.05]), np.linspace(-3.0, 3.0, 13)
    )
    title = f"{gait.gait_id}, {domain.stance.value} stance (nominal from the optimized gait)"
    written.append(
        save_figure(foot_placement_figure(sweep, title), args.out / "03_foot_placement.png")
    )
    config = MPCConfig()
    mpc = AnkleTorqueMPC(config)
    mpc.build(sagittal)
    responses = [mpc_response(mpc, delta) for delta in PERTURBATIONS_L]
    figure = mpc_responses_figure(responses, config.torque_bound_nm, title)
    written.append(save_figure(figure, args.out / "03_mpc_responses.png"))
    for file in written:
        print(f"wrote {file}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

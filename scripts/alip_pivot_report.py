"""Per gait of a library: the sagittal ALIP input about the sole midpoint and about the pivot on
the toe axis, the toe-motor torque, and the ankle MPC's margins (decision record 0301).

Usage (from the repository root)::

    PYTHONPATH=. python scripts/alip_pivot_report.py [--library library/walking.h5]

Everything is recomputed from the stored samples (contact wrench, toe torque, q, v, a), not
from the ``alip/*`` extras: u about a point is the stored contact wrench moved to it, and the
toe motor's share is −τ_toe + τ_foot along the toe axis (τ_foot from Pinocchio's RNEA without
the ground). The margins are those of the MPC the controller builds
(:class:`gaitlib.control.gaits.ControlGait`): how far u* may move up and down before a bound
(±23 N·m on u, ±23 N·m on the moment about the sole midpoint) is reached, the worst phase.
"""

from __future__ import annotations

import argparse

import numpy as np

from gaitlib.alip import MPCConfig, Plane
from gaitlib.alip.gait_samples import TorqueSource, domain_samples
from gaitlib.control.gaits import ControlGait
from gaitlib.library import GaitLibrary
from gaitlib.model.cassie import load_cassie


def report(path: str) -> str:
    robot = load_cassie()
    library = GaitLibrary.open(path)
    lines = [
        "| gait | max \\|u*\\| about the sole midpoint [N·m] | max \\|u*\\| about the toe axis "
        "| max \\|τ_toe\\| | max \\|u* − u_toe\\| | MPC margin before (up / down) "
        "| MPC margin now (up / down) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    bound = MPCConfig().torque_bound_nm
    for gait_id, gait in library.gaits.items():
        sole, pivot, toe, gap = [], [], [], []
        for domain in gait.domains:
            samples = domain_samples(robot, domain)
            u = samples.ankle_moment(Plane.SAGITTAL, TorqueSource.GROUND_MOMENT)
            u_toe = samples.ankle_moment(Plane.SAGITTAL, TorqueSource.TOE_MOTOR)
            sole.append(samples.ground_moment_about(samples.contact_point_world_m)[:, 1])
            pivot.append(u)
            toe.append(samples.toe_torque_nm)
            gap.append(u - u_toe)
        control = ControlGait.from_gait(gait, gait_id, robot, MPCConfig(), path)
        up, down = [], []
        for domain in control.domains.values():
            mpc = domain.mpc
            for s, u in zip(domain.sagittal.s, domain.sagittal.u_nm, strict=True):
                low, high = mpc.bounds_at(float(s))
                up.append(high - u)
                down.append(u - low)
        old = np.concatenate(sole)
        lines.append(
            f"| {gait_id} | {np.abs(old).max():.1f} | {np.abs(np.concatenate(pivot)).max():.2f} "
            f"| {np.abs(np.concatenate(toe)).max():.3f} | {np.abs(np.concatenate(gap)).max():.2f} "
            f"| {(bound - old).min():.1f} / {(old + bound).min():.1f} "
            f"| {min(up):.1f} / {min(down):.1f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", default="library/walking.h5", help="library file")
    print(report(parser.parse_args().library))


if __name__ == "__main__":
    main()

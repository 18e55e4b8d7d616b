"""Configurations of a MuJoCo Cassie that satisfy its closed chains and stand on the ground.

Both solvers are Gauss-Newton with minimum-norm steps over a chosen set of joints, on MuJoCo's
own equality residual (``efc_pos``) and Jacobian (``efc_J``) plus, for standing, site heights
and the centre of mass; they therefore work for any MJCF with ``connect`` (or other) equalities.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from gaitlib.errors import ModelError
from gaitlib.robot.conventions import RobotConventions
from gaitlib.sim.names import PELVIS_BODY, SIDES

_MAX_STEP = 0.2  # [rad] or [m], largest coordinate change per Gauss-Newton step
_RCOND = 1e-6  # singular values below this fraction of the largest are ignored


def joint_dofs(model: mujoco.MjModel, joints: Sequence[str]) -> np.ndarray:
    """DoF indices of the named joints (a ball has 3, a free joint 6).

    Raises:
        ModelError: a name is not a joint of ``model``.
    """
    dofs: list[int] = []
    for name in joints:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            raise ModelError(f"no joint named {name!r} to solve the pose with", field=name)
        adr = int(model.jnt_dofadr[jid])
        kind = int(model.jnt_type[jid])
        width = (
            6
            if kind == mujoco.mjtJoint.mjJNT_FREE
            else 3
            if kind == mujoco.mjtJoint.mjJNT_BALL
            else 1
        )
        dofs += range(adr, adr + width)
    return np.array(dofs, dtype=int)


def efc_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Dense ``efc_J`` (nefc × nv) of the last forward pass, whatever the storage."""
    if mujoco.mj_isSparse(model):
        J = np.zeros((data.nefc, model.nv))
        mujoco.mju_sparse2dense(
            J,
            data.efc_J,
            data.efc_J_rownnz[: data.nefc],
            data.efc_J_rowadr[: data.nefc],
            data.efc_J_colind,
        )
        return J
    return data.efc_J[: data.nefc * model.nv].reshape(data.nefc, model.nv).copy()


def connect_errors(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Distance [m] between the two anchors of every ``connect`` equality (0 for other kinds).

    Read from ``efc_pos`` of the last forward pass (``mj_step`` or ``mj_forward``).
    """
    n = data.nefc
    rows = data.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    squares = np.bincount(data.efc_id[:n][rows], data.efc_pos[:n][rows] ** 2, minlength=model.neq)
    errors = np.sqrt(squares[: model.neq])
    errors[model.eq_type != mujoco.mjtEq.mjEQ_CONNECT] = 0.0
    return errors


Extra = Callable[[mujoco.MjModel, mujoco.MjData], tuple[np.ndarray, np.ndarray]]


def _solve(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    dofs: np.ndarray,
    extra: Extra | None,
    tol: float,
    max_iter: int,
    what: str,
) -> np.ndarray:
    """Drive the equality residuals (and ``extra``'s) to zero by moving ``dofs`` only.

    Stops when a step no longer halves the residual once it is below ``tol``: the SDF's rounded
    angles leave about 2e-8 m that no joint can remove.
    """
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    best, best_qpos = np.inf, data.qpos.copy()
    for _ in range(max_iter):
        mujoco.mj_fwdPosition(model, data)
        rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        r = data.efc_pos[: data.nefc][rows]
        J = efc_jacobian(model, data)[rows]
        if extra is not None:
            r_extra, J_extra = extra(model, data)
            r, J = np.concatenate([r, r_extra]), np.vstack([J, J_extra])
        residual = float(np.abs(r).max()) if r.size else 0.0
        if best < tol and residual >= 0.5 * best:
            break
        if residual < best:
            best, best_qpos = residual, data.qpos.copy()
        if residual < 1e-12:
            break
        step = np.zeros(model.nv)
        step[dofs] = -np.linalg.lstsq(J[:, dofs], r, rcond=_RCOND)[0]
        largest = np.abs(step).max()
        if largest > _MAX_STEP:  # keep far starts from wrapping joints around
            step *= _MAX_STEP / largest
        mujoco.mj_integratePos(model, data.qpos, step, 1.0)
    if best > tol:
        raise ModelError(f"could not {what} (residual {best:.2e} > {tol:.0e})")
    return _wrap_hinges(model, best_qpos)


def _wrap_hinges(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """Hinge angles moved by whole turns into their range (unlimited ones into [-pi, pi))."""
    qpos = qpos.copy()
    for j in range(model.njnt):
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        adr = model.jnt_qposadr[j]
        centre = model.jnt_range[j].mean() if model.jnt_limited[j] else 0.0
        qpos[adr] = centre + (qpos[adr] - centre + np.pi) % (2 * np.pi) - np.pi
    return qpos


def project_onto_equalities(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    free_joints: Sequence[str],
    tol: float = 1e-6,
    max_iter: int = 50,
) -> np.ndarray:
    """``qpos`` with only ``free_joints`` moved so that every equality constraint holds.

    Raises:
        ModelError: a joint is unknown, or the residual stays above ``tol`` [m].
    """
    dofs = joint_dofs(model, free_joints)
    return _solve(
        model, qpos, dofs, None, tol, max_iter, "put the pose on the equality constraints"
    )


def balanced_on_ground(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    free_joints: Sequence[str],
    sole_sites: Sequence[str],
    root_body: str,
    tol: float = 1e-6,
    max_iter: int = 100,
) -> np.ndarray:
    """A standing pose: equalities hold, every sole site at ``z = 0``, CoM above their middle.

    The root's height and ``free_joints`` move (the root's orientation and horizontal position
    do not); then the root is shifted so that the sites' middle is at ``x = y = 0``.

    Raises:
        ModelError: a name is unknown or the pose cannot be reached.
    """
    sites = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in sole_sites]
    if min(sites) < 0:
        missing = [s for s, i in zip(sole_sites, sites, strict=True) if i < 0]
        raise ModelError(f"no site named {', '.join(missing)}", field="sites")
    root = model.body(root_body).id
    free_adr = int(model.jnt_dofadr[model.body_jntadr[root]])
    dofs = np.concatenate([[free_adr + 2], joint_dofs(model, free_joints)])

    def extra(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        rows, jac = [], []
        xs, jxs = [], []
        for s in sites:
            jp = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jp, None, s)
            rows.append(d.site_xpos[s][2])
            jac.append(jp[2])
            xs.append(d.site_xpos[s][0])
            jxs.append(jp[0])
        jc = np.zeros((3, m.nv))
        mujoco.mj_jacSubtreeCom(m, d, jc, root)
        rows.append(d.subtree_com[root][0] - np.mean(xs))
        jac.append(jc[0] - np.mean(jxs, axis=0))
        return np.array(rows), np.array(jac)

    q = _solve(model, qpos, dofs, extra, tol, max_iter, "stand the pose on the ground")
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    centre = np.mean([data.site_xpos[s] for s in sites], axis=0)
    adr = int(model.jnt_qposadr[model.body_jntadr[root]])
    q[adr : adr + 2] -= centre[:2]
    return q


def standing_from_design(model: mujoco.MjModel, conventions: RobotConventions) -> np.ndarray:
    """The design model's standing pose in ``model``'s coordinates, standing on the ground.

    The design pose (:func:`gaitlib.model.standing_configuration`) is mapped through
    ``conventions`` (the model's joint zeros and signs relative to the design's); the rods and
    cranks start as gaitlib's parallelogram linkage has them (crank = foot angle, plantar rod
    parallel to the tarsus) and are solved onto the model's ``connect`` equalities; then hip
    pitch, knee, tarsus and toe move by a few hundredths of a radian so that the toe and heel
    sites of both feet are on ``z = 0`` and the centre of mass is above their middle
    (:func:`balanced_on_ground`), as for gaitlib's own keyframe.

    Raises:
        ModelError: a joint or site is missing, or the pose cannot be reached.
    """
    from gaitlib.model.cassie import load_cassie, standing_configuration

    robot = load_cassie()
    q_design = robot.to_pinocchio_q(standing_configuration(robot))
    design = {name: float(q_design[robot.joints[name].index + 1]) for name in robot.joint_names}
    for side in SIDES:
        design[f"{side}-foot-crank"] = design[f"{side}-foot"]
        design[f"{side}-plantar-rod"] = -design[f"{side}-foot"]
        design[f"{side}-heel-spring"] = 0.0
    qpos = model.qpos0.copy()
    qpos[0:3] = q_design[0:3]
    qpos[3:7] = (q_design[6], q_design[3], q_design[4], q_design[5])  # x y z w -> w x y z
    for name, value in conventions.positions_to_robot(design).items():
        qpos[model.joint(name).qposadr[0]] = value
    for ball in conventions.balls:
        adr = model.joint(ball.name).qposadr[0]
        qpos[adr : adr + 4] = conventions.ball_to_robot(ball.name, (1.0, 0.0, 0.0, 0.0))
    rods = [f"{side}-{j}" for side in SIDES for j in ("achilles-rod", "foot-crank", "plantar-rod")]
    # Another model's rods and points differ from the SDF's by tenths of a millimetre: the
    # tarsus takes up the difference (the heel springs stay at rest).
    tarsi = [f"{side}-tarsus" for side in SIDES]
    qpos = project_onto_equalities(model, qpos, rods + tarsi)
    legs = [f"{side}-{j}" for side in SIDES for j in ("hip-pitch", "knee", "tarsus", "foot")]
    soles = [f"{side}-{p}" for side in SIDES for p in ("toe", "heel")]
    return balanced_on_ground(model, qpos, legs + rods, soles, PELVIS_BODY)

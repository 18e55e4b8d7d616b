"""Which differences between gaitlib's Cassie and Agility's MuJoCo file matter to the walk.

Usage::

    python benchmarks/agility_differences.py --agility /tmp/agility/menagerie/cassie.xml \\
        [--scenario agility/treadmill_flat_0.5_to_2.0mps] [--duration 30] [--seeds 0] \\
        [--out-dir /tmp/agility-differences] [--workers 2] [--only NAME ...]

Agility's file (cassie-mujoco-sim ``model/cassie.xml`` or Menagerie's
``agility_cassie/cassie.xml``) is read from where you put it; it is never part of gaitlib.
Two families of models are written into ``--out-dir`` and walked with the walking controller on
the shipped library (its design model is never changed):

* ``ours + X``: gaitlib's model written in Agility's form
  (:func:`gaitlib.sim.agility_style.write_agility_style_mjcf`) with ONE property taken from
  Agility's file;
* ``agility - X``: Agility's file with ONE property set to gaitlib's.

Properties (``PROPERTIES``): the sole capsule's geometry, the sole contact (condim and
torsional friction), the friction cone and ``impratio``, the solver, the closed chains'
``solref``/``solimp``, the knee-spring links' mass, the rotor armature. Damping, joint limits
and the time step are the same in both files (checked by ``--check``), so they are not rows.

Printed: a table per run (fell, time of the fall, steps, pass/fail reasons, steady speed RMS,
stance time within the ±23 N·m ankle band, largest closed-chain gap, largest pelvis tilt); the
last line is one JSON object with the rows.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import warnings
import xml.etree.ElementTree as ET
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from gaitlib.model.source import generated_model_dir
from gaitlib.sim.agility_style import write_agility_style_mjcf
from gaitlib.sim.mjcf import MJCF_FILE

SIDES = ("left", "right")
MOTOR_JOINTS = ("hip-roll", "hip-yaw", "hip-pitch", "knee")


def _bodies(root: ET.Element) -> dict[str, ET.Element]:
    return {b.get("name"): b for b in root.iter("body") if b.get("name")}


def _joints(root: ET.Element) -> dict[str, ET.Element]:
    return {j.get("name"): j for j in root.iter("joint") if j.get("name")}


def _sole(root: ET.Element, side: str) -> ET.Element:
    """The colliding geom of a foot body (not a mesh)."""
    foot = _bodies(root)[f"{side}-foot"]
    geoms = [g for g in foot.findall("geom") if g.get("type", "capsule") != "mesh"]
    geoms = [g for g in geoms if g.get("mesh") is None and g.get("class") != "visual"]
    if len(geoms) != 1:
        raise SystemExit(f"expected one collision geom on {side}-foot, found {len(geoms)}")
    return geoms[0]


def _option(root: ET.Element) -> ET.Element:
    option = root.find("option")
    if option is None:
        option = ET.Element("option")
        root.insert(1, option)
    return option


# --- one property each: (set_like_agility, set_like_gaitlib) ----------------------------------
def _soles_agility(root, agility):
    for side in SIDES:
        sole, theirs = _sole(root, side), _sole(agility, side)
        sole.set("size", theirs.get("size"))
        sole.set("fromto", theirs.get("fromto"))


def _soles_ours(root, ours):
    for side in SIDES:
        sole, mine = _sole(root, side), _sole(ours, side)
        sole.set("size", mine.get("size"))
        sole.set("fromto", mine.get("fromto"))


def _sole_contact_agility(root, _):
    for side in SIDES:  # Agility's default geom: condim 1 (the surface's 3 wins), no torsion
        sole = _sole(root, side)
        sole.set("condim", "1")
        sole.set("friction", "1 0.005 0.0001")


def _sole_contact_ours(root, _):
    for side in SIDES:
        sole = _sole(root, side)
        sole.set("condim", "4")
        sole.set("friction", "1 0.02 0.0001")


def _cone_agility(root, _):
    option = _option(root)
    option.attrib.pop("cone", None)
    option.attrib.pop("impratio", None)


def _cone_ours(root, _):
    option = _option(root)
    option.set("cone", "elliptic")
    option.set("impratio", "100")


def _solver_pgs(root, _):
    option = _option(root)
    option.set("solver", "PGS")
    option.set("iterations", "50")


def _solver_newton(root, _):
    option = _option(root)
    option.attrib.pop("solver", None)
    option.attrib.pop("iterations", None)


def _equality(root, solref: str, solimp: str | None):
    for connect in root.find("equality"):
        connect.set("solref", solref)
        if solimp is None:
            connect.attrib.pop("solimp", None)
            connect.set("solimp", "0.9 0.95 0.001")  # MuJoCo's default
        else:
            connect.set("solimp", solimp)


def _knee_springs_agility(root, agility):
    bodies, theirs = _bodies(root), _bodies(agility)
    for side in SIDES:
        spring = theirs[f"{side}-knee-spring"]
        new = ET.SubElement(bodies[f"{side}-knee"], "body", {"name": spring.get("name")})
        new.set("pos", spring.get("pos"))
        new.append(spring.find("inertial"))


def _knee_springs_ours(root, _):
    bodies = _bodies(root)
    for side in SIDES:
        bodies[f"{side}-knee"].remove(bodies[f"{side}-knee-spring"])


def _armature(root, values: dict[str, str], toe_joint: str):
    joints = _joints(root)
    for side in SIDES:
        for name in MOTOR_JOINTS:
            joints[f"{side}-{name}"].set("armature", values[name])
        for name in ("foot", "foot-crank"):
            joints[f"{side}-{name}"].attrib.pop("armature", None)
        joints[f"{side}-{toe_joint}"].set("armature", values["toe"])


def _armature_of(root, toe_joint: str) -> dict[str, str]:
    joints = _joints(root)
    values = {name: joints[f"left-{name}"].get("armature") for name in MOTOR_JOINTS}
    values["toe"] = joints[f"left-{toe_joint}"].get("armature")
    return values


@dataclasses.dataclass(frozen=True)
class Property:
    name: str
    what: str


PROPERTIES = (
    Property("soles", "foot capsule: r 0.02 m, 0.16 m long (Agility) vs r 0.0168, 0.18 m"),
    Property("sole_contact", "sole condim 1 + torsion 0.005 (Agility) vs condim 4 + 0.02"),
    Property("cone", "pyramidal cone, impratio 1 (Agility) vs elliptic, impratio 100"),
    Property("solver", "PGS 50 iterations (cassie-mujoco-sim) vs Newton"),
    Property("equality", "connect solref 0.005 1, default solimp (Agility) vs 0.002 1, 0.95 0.99"),
    Property("knee_springs", "knee-spring links, +0.372 kg (Agility) vs none"),
    Property("armature", "armature 0.038/0.093/0.012 (Agility) vs 0.046/0.059/0.025"),
)


def write_variants(agility_path: Path, out_dir: Path) -> dict[str, Path]:
    """Every model of the table, written into ``out_dir``; by row name."""
    out_dir.mkdir(parents=True, exist_ok=True)
    base = write_agility_style_mjcf(out_dir, name="ours.xml")
    ours_text = base.read_text(encoding="utf-8")
    ours_native = ET.fromstring((generated_model_dir() / MJCF_FILE).read_text(encoding="utf-8"))
    agility_text = agility_path.read_text(encoding="utf-8")
    agility = ET.fromstring(agility_text)
    # Agility's file keeps its own folder for meshes (missing: left out with a warning)
    mesh_root = agility_path.parent
    arm_agility = _armature_of(agility, "foot")
    arm_ours = _armature_of(ours_native, "foot-crank")
    edits = {
        "soles": (lambda r: _soles_agility(r, agility), lambda r: _soles_ours(r, ours_native)),
        "sole_contact": (
            lambda r: _sole_contact_agility(r, agility),
            lambda r: _sole_contact_ours(r, None),
        ),
        "cone": (lambda r: _cone_agility(r, None), lambda r: _cone_ours(r, None)),
        "solver": (lambda r: _solver_pgs(r, None), lambda r: _solver_newton(r, None)),
        "equality": (
            lambda r: _equality(r, "0.005 1", None),
            lambda r: _equality(r, "0.002 1", "0.95 0.99 0.001"),
        ),
        "knee_springs": (
            lambda r: _knee_springs_agility(r, agility),
            lambda r: _knee_springs_ours(r, None),
        ),
        "armature": (
            lambda r: _armature(r, arm_agility, "foot-crank"),
            lambda r: _armature(r, arm_ours, "foot"),
        ),
    }
    paths = {"ours": base, "agility": agility_path}
    for prop in PROPERTIES:
        to_agility, to_ours = edits[prop.name]
        root = ET.fromstring(ours_text)
        to_agility(root)
        paths[f"ours + {prop.name}"] = _write(root, out_dir / f"ours+{prop.name}.xml")
        root = ET.fromstring(agility_text)
        for compiler in root.iter("compiler"):
            if compiler.get("meshdir"):
                compiler.set("meshdir", str(mesh_root / compiler.get("meshdir")))
        to_ours(root)
        paths[f"agility - {prop.name}"] = _write(root, out_dir / f"agility-{prop.name}.xml")
    return paths


def _write(root: ET.Element, path: Path) -> Path:
    ET.ElementTree(root).write(path, encoding="unicode")
    return path


def _run(args: tuple[str, str, str, float, int, float | None, str]) -> dict:
    row, mjcf, scenario, duration, seed, start_x, out = args
    warnings.simplefilter("ignore")
    from gaitlib.resources import Kind, resolve
    from gaitlib.sim.model import load_mujoco_model
    from gaitlib.sim.runner import run_scenario
    from gaitlib.sim.scenario import load_scenario

    sc = load_scenario(resolve(Kind.SCENARIOS, scenario))
    sc = dataclasses.replace(sc, duration_s=duration)
    if start_x is not None:  # where the robot starts: the walkway's first belt footfall moves
        sc = dataclasses.replace(sc, robot=dataclasses.replace(sc.robot, start_x_m=start_x))
    m = run_scenario(
        sc,
        "walking",
        out,
        seed,
        cassie=load_mujoco_model(mjcf),
        library=resolve(Kind.LIBRARIES, "walking"),
        plots=False,
    )
    crit = m["criteria"]
    windows = crit["speed_tracking"].get("windows") or [{}]
    return {
        "row": row,
        "seed": seed,
        "start_x_m": sc.robot.start_x_m,
        "passed": m["passed"],
        "fell": m["fell"],
        "fall_time_s": m["fall_time_s"],
        "steps": m["steps_taken"],
        "failure_reasons": m["failure_reasons"],
        "worst_speed_rms_mps": max((w.get("rms_error_mps") or 0.0) for w in windows),
        "ankle_within_band_fraction": crit["ankle_torque"].get("fraction_within_band"),
        "max_connect_error_mm": 1000 * m["max_connect_error_m"],
        "max_tilt_deg": crit["no_fall"].get("max_pelvis_tilt_deg"),
    }


def _fmt(v, spec: str) -> str:
    return "—" if v is None else format(v, spec)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agility", type=Path, required=True, help="Agility's MJCF file")
    p.add_argument("--scenario", default="agility/treadmill_flat_0.5_to_2.0mps")
    p.add_argument("--duration", type=float, default=30.0, help="[s]")
    p.add_argument("--seeds", type=int, nargs="+", default=[0])
    p.add_argument("--start-x", type=float, nargs="+", help="robot.start_x_m values [m]")
    p.add_argument("--out-dir", type=Path, default=Path("agility_differences_out"))
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--only", nargs="+", help="row names (default: all)")
    a = p.parse_args(argv)
    paths = write_variants(a.agility.resolve(), a.out_dir / "models")
    rows = [r for r in paths if not a.only or r in a.only]
    starts = a.start_x or [None]
    jobs = [
        (
            r,
            str(paths[r]),
            a.scenario,
            a.duration,
            s,
            x,
            str(a.out_dir / f"{r}_{s}_{x}".replace(" ", "")),
        )
        for r in rows
        for s in a.seeds
        for x in starts
    ]
    with ProcessPoolExecutor(max_workers=a.workers) as pool:
        results = list(pool.map(_run, jobs))
    print(f"scenario {a.scenario}, {a.duration:g} s, Agility's file {a.agility.name}")
    print(
        "| model | seed | start x [m] | passed | fall [s] | steps | speed RMS [m/s] | "
        "ankle in band | chain gap [mm] | tilt [°] | reasons |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in results:
        print(
            f"| {r['row']} | {r['seed']} | {r['start_x_m']:g} | {'yes' if r['passed'] else 'no'} | "
            f"{_fmt(r['fall_time_s'], '.2f')} | {r['steps']} | "
            f"{_fmt(r['worst_speed_rms_mps'], '.3f')} | "
            f"{_fmt(r['ankle_within_band_fraction'], '.1%')} | "
            f"{r['max_connect_error_mm']:.1f} | {_fmt(r['max_tilt_deg'], '.1f')} | "
            f"{', '.join(r['failure_reasons']) or '—'} |"
        )
    print(json.dumps({"scenario": a.scenario, "duration_s": a.duration, "rows": results}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

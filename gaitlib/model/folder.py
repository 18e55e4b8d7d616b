"""The model folder ``models/cassie/`` as a whole, as ``gaitlib model convert`` writes it.

Menagerie-style, the folder opens as it is: ``cassie_mujoco.xml`` names its meshes without a
folder and sets ``<compiler meshdir="assets"/>`` (an element of its own), and ``assets/``
beside it holds the STL files copied from the installed ``example-robot-data``, so MuJoCo
resolves them relative to the file (``mujoco.MjModel.from_xml_path``,
``python -m mujoco.viewer``) from a checkout or from the
installed package (``gaitlib/_models/cassie``).

=====================  ==============================================================
file                   written by
=====================  ==============================================================
``cassie.urdf``        :func:`gaitlib.model.design_files.write_design_model`
``cassie.toml``        the same (the description, with the URDF's SHA-256)
``cassie_mujoco.xml``  :func:`mujoco_model_text`: :func:`gaitlib.sim.mjcf.cassie_mjcf_text`
                       with the mesh folder set (and the header saying so)
``assets/*.stl``       :func:`copy_mesh_assets`: the meshes the MJCF names, byte for byte
=====================  ==============================================================

The MuJoCo generator lives in :mod:`gaitlib.sim` (it needs MuJoCo to solve the keyframe); it is
imported only when the folder is written.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from gaitlib.errors import ModelError
from gaitlib.model.design_files import write_design_model
from gaitlib.model.source import cassie_description_dir

ASSETS_DIR = "assets"
MJCF_FILE = "cassie_mujoco.xml"

_COMPILER = '  <compiler angle="radian" autolimits="true"/>'
_HEADER = (
    "  Do not edit: regenerate with gaitlib.sim.mjcf.write_cassie_mjcf(). Load it with\n"
    "  gaitlib.sim.load_mujoco_model(), which sets meshdir to the installed package's meshes.\n"
)
_FOLDER_HEADER = (
    "  Do not edit: regenerate with `gaitlib model convert`. Its meshes are in assets/ beside\n"
    "  this file (copied from example-robot-data): it opens in plain MuJoCo as it is.\n"
)
_MESH_FILE = re.compile(r'<mesh [^>]*file="([^"]+)"')


def mujoco_model_text() -> str:
    """The folder's ``cassie_mujoco.xml``: the generated MJCF reading its meshes from assets/.

    Raises:
        ModelError: the generator's text no longer has the compiler line or header edited here.
    """
    from gaitlib.sim.mjcf import cassie_mjcf_text

    text = cassie_mjcf_text()
    if _COMPILER not in text or _HEADER not in text:
        raise ModelError(
            "gaitlib.sim.mjcf changed its compiler line or header; update "
            "gaitlib.model.folder to set the mesh folder"
        )
    # Its own element before the generator's: a later <compiler meshdir> (a user's edit of a
    # copy) still overrides it, and the generator's line stays as it writes it.
    compiler = f'  <compiler meshdir="{ASSETS_DIR}"/>\n{_COMPILER}'
    return text.replace(_COMPILER, compiler, 1).replace(_HEADER, _FOLDER_HEADER, 1)


def mesh_files(mjcf_text: str) -> list[str]:
    """The mesh file names an MJCF text refers to, sorted, each once."""
    return sorted(set(_MESH_FILE.findall(mjcf_text)))


def copy_mesh_assets(
    names: list[str], out_dir: Path, description_dir: Path | None = None
) -> list[Path]:
    """Copy the named meshes of the installed description into ``out_dir/assets``.

    Stale files in ``assets/`` are removed, so the folder holds exactly what the MJCF names.
    """
    source = (description_dir or cassie_description_dir()) / "meshes"
    missing = [name for name in names if not (source / name).is_file()]
    if missing:
        raise ModelError(f"meshes missing from example-robot-data: {', '.join(missing)}", source)
    assets = out_dir / ASSETS_DIR
    assets.mkdir(parents=True, exist_ok=True)
    for stale in assets.iterdir():
        if stale.name not in names:
            stale.unlink()
    written = []
    for name in names:
        shutil.copyfile(source / name, assets / name)
        written.append(assets / name)
    return written


def write_model_folder(out_dir: Path | str) -> list[Path]:
    """Write the whole model folder into ``out_dir``; returns the files written.

    Raises:
        ModelError: the source description is missing or a file cannot be written.
    """
    out_dir = Path(out_dir)
    try:
        urdf, toml = write_design_model(out_dir)
        text = mujoco_model_text()
        mjcf = out_dir / MJCF_FILE
        tmp = mjcf.with_suffix(".xml.tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(mjcf)
        meshes = copy_mesh_assets(mesh_files(text), out_dir)
    except OSError as err:
        raise ModelError(f"cannot write the model folder ({err})", out_dir) from err
    return [urdf, toml, mjcf, *meshes]

"""Where the robot description files live: the ``example-robot-data`` package and our own copy.

Two places matter:

* the *source*: ``cassie_description`` installed by the ``example-robot-data`` PyPI package under
  ``site-packages/cmeel.prefix/share/example-robot-data/robots/``;
* the *generated* design model (``models/cassie/`` in a source checkout, shipped inside the wheel
  as ``gaitlib/_models/cassie``).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
from pathlib import Path

from gaitlib.errors import ModelError

_ERD_SUBDIR = "cmeel.prefix/share/example-robot-data/robots/cassie_description"


def example_robot_data_version() -> str:
    """Version string of the installed ``example-robot-data`` package."""
    try:
        return importlib.metadata.version("example-robot-data")
    except importlib.metadata.PackageNotFoundError as err:
        raise ModelError(
            "the example-robot-data package is not installed; run `pip install example-robot-data`"
        ) from err


def cassie_description_dir() -> Path:
    """The installed ``cassie_description`` folder (SDF, SRDF, meshes).

    Raises:
        ModelError: example-robot-data is missing or does not contain the Cassie description.
    """
    example_robot_data_version()  # raises a clear error when missing
    dist = importlib.metadata.distribution("example-robot-data")
    path = Path(str(dist.locate_file(_ERD_SUBDIR)))
    if not (path / "robots" / "cassie_v2.sdf").is_file():
        raise ModelError(
            "example-robot-data is installed but has no Cassie description "
            "(robots/cassie_v2.sdf); reinstall it with `pip install --force-reinstall "
            "example-robot-data`",
            path,
        )
    return path


def generated_model_dir() -> Path:
    """Folder holding the generated ``cassie.urdf`` and ``cassie.toml``.

    In an installed wheel this is ``gaitlib/_models/cassie``; in a source checkout (editable
    install or ``PYTHONPATH``) it is ``models/cassie`` at the repository root.
    """
    package_root = Path(__file__).resolve().parent.parent
    candidates = [package_root / "_models" / "cassie", package_root.parent / "models" / "cassie"]
    for candidate in candidates:
        if (candidate / "cassie.urdf").is_file():
            return candidate
    raise ModelError(
        "the generated Cassie model is missing; searched "
        + ", ".join(str(c) for c in candidates)
        + ". Regenerate it with `gaitlib model convert` from a source checkout"
    )


def sha256_of(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()

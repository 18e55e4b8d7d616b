"""Exporting a library for controllers outside Python: JSON, MATLAB ``.mat`` and a C header.

Every format carries, per gait: id, operating point, step duration, phase definition, Bézier
degree and, per domain, stance foot and control points ``alpha`` (outputs × degree + 1), plus the
nominal ALIP quantities stored as domain extras ``alip/*`` with their sample times; and, once,
the output names, the model and the source file. ``docs/exports.md`` documents the layouts.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

import gaitlib
from gaitlib.errors import GaitlibError
from gaitlib.library.reader import GaitLibrary
from gaitlib.library.records import GaitRecord, Phase

ALIP_PREFIX = "alip/"
EXPORT_VERSION = "1.0"
PHASE_DEFINITIONS = {
    Phase.TIME: "s = (t - t_domain_start) / step_duration_s, in [0, 1]",
    Phase.STATE: "s from the stance-leg progression, normalised to [0, 1] over the step",
}


class ExportFormat(Enum):
    """The export formats."""

    JSON = "json"
    MAT = "mat"
    C_HEADER = "c-header"

    @property
    def suffix(self) -> str:
        return {"json": ".json", "mat": ".mat", "c-header": ".h"}[self.value]


class ExportError(GaitlibError, ValueError):
    """A library cannot be exported in the requested format (the message says why and how)."""


def _alip_names(gait: GaitRecord) -> list[str]:
    """ALIP quantity names present in every domain of the gait, sorted."""
    sets = [
        {k[len(ALIP_PREFIX) :] for k in d.extras if k.startswith(ALIP_PREFIX)} for d in gait.domains
    ]
    return sorted(set.intersection(*sets)) if sets else []


def gait_payload(gait: GaitRecord) -> dict[str, Any]:
    """One gait as plain Python data (lists of floats), the content all formats share."""
    alip = _alip_names(gait)
    return {
        "id": gait.gait_id,
        "incline_deg": gait.incline_deg,
        "speed_mps": gait.speed_mps,
        "step_duration_s": gait.step_duration_s,
        "bezier_degree": gait.bezier_degree,
        "phase": gait.phase.value,
        "phase_definition": PHASE_DEFINITIONS[gait.phase],
        "verified": gait.verified,
        "domains": [
            {
                "stance": d.stance.value,
                "contact_frame": d.contact_frame,
                "duration_s": float(d.t[-1] - d.t[0]),
                "alpha": d.alpha.tolist(),
                "alip": {
                    "t_s": (d.t - d.t[0]).tolist(),
                    **{name: d.extras[ALIP_PREFIX + name].ravel().tolist() for name in alip},
                },
            }
            for d in gait.domains
        ],
    }


def library_payload(library: GaitLibrary) -> dict[str, Any]:
    """The whole export as plain Python data."""
    source = library.path
    digest = hashlib.sha256(source.read_bytes()).hexdigest() if source else ""
    return {
        "format": "gaitlib.export",
        "export_version": EXPORT_VERSION,
        "gaitlib_version": gaitlib.__version__,
        "source": {"file": source.name if source else "", "sha256": digest},
        "model": {"name": library.model.name, "urdf_sha256": library.model.urdf_sha256},
        "output_names": list(library.model.output_names),
        "units": {
            "alpha": "per output: rad for angles, m for positions (docs/virtual-constraints.md)",
            "alip": "theta [rad], L [kg·m²/s], r [m], rdot [m/s]; t_s [s] from domain start",
        },
        "gaits": [gait_payload(g) for g in library],
    }


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_safe(v) for v in value]
    return value


def write_json(library: GaitLibrary, out: Path) -> Path:
    """JSON: the payload of :func:`library_payload`; NaN and infinities become ``null``."""
    text = json.dumps(_json_safe(library_payload(library)), indent=1, allow_nan=False)
    out.write_text(text + "\n", encoding="utf-8")
    return out


def _uniform(library: GaitLibrary, fmt: ExportFormat) -> tuple[int, int, int]:
    """(domains, outputs, degree) shared by every gait, as the array formats need."""
    shapes = {(len(g.domains), *g.domains[0].alpha.shape) for g in library}
    if len(shapes) != 1:
        raise ExportError(
            f"{library.path}: the {fmt.value} export needs every gait to have the same number "
            f"of domains, outputs and Bézier degree; found {sorted(shapes)}. Export to json, "
            "or split the library"
        )
    n_domains, n_outputs, n_coefficients = shapes.pop()
    return n_domains, n_outputs, n_coefficients - 1


def _alip_arrays(library: GaitLibrary) -> tuple[list[str], int, dict[str, np.ndarray]]:
    """ALIP names common to all gaits, the longest domain, and padded arrays (NaN-filled)."""
    gaits = list(library)
    names = sorted(set.intersection(*(set(_alip_names(g)) for g in gaits))) if gaits else []
    n_max = max((d.n_samples for g in gaits for d in g.domains), default=0)
    n_domains = len(gaits[0].domains) if gaits else 0
    arrays = {"t_s": np.full((len(gaits), n_domains, n_max), np.nan)}
    arrays.update({n: np.full((len(gaits), n_domains, n_max), np.nan) for n in names})
    counts = np.zeros((len(gaits), n_domains), dtype=np.int64)
    for i, g in enumerate(gaits):
        for k, d in enumerate(g.domains):
            counts[i, k] = d.n_samples
            arrays["t_s"][i, k, : d.n_samples] = d.t - d.t[0]
            for n in names:
                arrays[n][i, k, : d.n_samples] = d.extras[ALIP_PREFIX + n].ravel()
    arrays["n_samples"] = counts
    return names, n_max, arrays


def write_mat(library: GaitLibrary, out: Path) -> Path:
    """MATLAB ``.mat`` (v5, :func:`scipy.io.savemat`): arrays indexed [gait, domain, ...]."""
    from scipy.io import savemat

    n_domains, n_outputs, degree = _uniform(library, ExportFormat.MAT)
    gaits = list(library)
    names, _, alip = _alip_arrays(library)
    payload = library_payload(library)
    content = {
        "export_version": EXPORT_VERSION,
        "gaitlib_version": gaitlib.__version__,
        "source_file": payload["source"]["file"],
        "source_sha256": payload["source"]["sha256"],
        "model_name": library.model.name,
        "output_names": np.array(library.model.output_names, dtype=object),
        "gait_ids": np.array([g.gait_id for g in gaits], dtype=object),
        "incline_deg": np.array([g.incline_deg for g in gaits]),
        "speed_mps": np.array([g.speed_mps for g in gaits]),
        "step_duration_s": np.array([g.step_duration_s for g in gaits]),
        "bezier_degree": degree,
        "phase": np.array([g.phase.value for g in gaits], dtype=object),
        "phase_definition": PHASE_DEFINITIONS[Phase.TIME],
        "verified": np.array([g.verified for g in gaits]),
        "stance_is_left": np.array([[d.stance.value == "left" for d in g.domains] for g in gaits]),
        "alpha": np.array([[d.alpha for d in g.domains] for g in gaits]).reshape(
            len(gaits), n_domains, n_outputs, degree + 1
        ),
        "alip_names": np.array(names, dtype=object),
        "alip": {name: alip[name] for name in ["t_s", *names]},
        "alip_n_samples": alip["n_samples"],
    }
    savemat(out, content, do_compression=True, oned_as="column")
    return out


_IDENTIFIER = re.compile(r"[^A-Za-z0-9_]")


def _c_identifier(name: str) -> str:
    return _IDENTIFIER.sub("_", name)


def _c_number(x: float) -> str:
    if not math.isfinite(x):
        return "NAN" if math.isnan(x) else ("INFINITY" if x > 0 else "-INFINITY")
    text = f"{x:.17g}"
    return text if any(c in text for c in ".eE") else text + ".0"


def _c_array(values: np.ndarray, indent: str = "    ") -> str:
    """A nested C initializer for a numeric array."""
    values = np.asarray(values)
    if values.ndim == 1:
        items = [_c_number(float(v)) for v in values]
        lines = [", ".join(items[i : i + 4]) for i in range(0, len(items), 4)]
        return "{" + (",\n" + indent).join(lines) + "}"
    inner = [_c_array(v, indent + "  ") for v in values]
    return "{\n" + indent + (",\n" + indent).join(inner) + "\n" + indent[:-2] + "}"


def _c_string(text: str) -> str:
    return json.dumps(text, ensure_ascii=True)  # a valid C string literal for plain text


def write_c_header(library: GaitLibrary, out: Path, prefix: str = "gaitlib") -> Path:
    """A self-contained C99/C++ header of ``static const`` arrays and ``#define`` sizes."""
    n_domains, n_outputs, degree = _uniform(library, ExportFormat.C_HEADER)
    gaits = list(library)
    names, n_max, alip = _alip_arrays(library)
    upper, lower = prefix.upper(), prefix.lower()
    guard = f"{upper}_{_c_identifier(Path(out).stem).upper()}_H"
    payload = library_payload(library)
    lines = [
        f"/* Gait library exported by gaitlib {gaitlib.__version__} (export {EXPORT_VERSION}).",
        f" * Source: {payload['source']['file']} (sha256 {payload['source']['sha256']}).",
        f" * Model: {library.model.name} (urdf sha256 {library.model.urdf_sha256}).",
        " * Arrays are indexed [gait][domain][...]; see docs/exports.md of gaitlib.",
        f" * Phase: {PHASE_DEFINITIONS[Phase.TIME]}; a gait g whose",
        f" * {lower}_phase_is_state[g] is 1 uses a state-based phase instead.",
        " * Bezier: y_i(s) = sum_k alpha[g][d][i][k] * C(M,k) s^k (1-s)^(M-k), M = BEZIER_DEGREE.",
        " * ALIP arrays are padded with NAN after alip_n_samples[g][d] samples. */",
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "#include <math.h> /* NAN */",
        "",
        f"#define {upper}_N_GAITS {len(gaits)}",
        f"#define {upper}_N_DOMAINS {n_domains}",
        f"#define {upper}_N_OUTPUTS {n_outputs}",
        f"#define {upper}_BEZIER_DEGREE {degree}",
        f"#define {upper}_N_COEFFICIENTS {degree + 1}",
        f"#define {upper}_N_ALIP {len(names)}",
        f"#define {upper}_MAX_ALIP_SAMPLES {n_max}",
        f"#define {upper}_PHASE_TIME 0",
        f"#define {upper}_PHASE_STATE 1",
        "",
    ]
    for i, name in enumerate(library.model.output_names):
        lines.append(f"#define {upper}_OUTPUT_{_c_identifier(name).upper()} {i}")
    lines.append("")
    n_g, n_d, n_o = f"{upper}_N_GAITS", f"{upper}_N_DOMAINS", f"{upper}_N_OUTPUTS"
    n_c, n_s = f"{upper}_N_COEFFICIENTS", f"{upper}_MAX_ALIP_SAMPLES"

    def strings(name: str, items: list[str], size: str) -> None:
        body = ",\n    ".join(_c_string(s) for s in items)
        lines.append(f"static const char *const {lower}_{name}[{size}] = {{\n    {body}\n}};")

    def doubles(name: str, values: np.ndarray, dims: str, unit: str = "") -> None:
        comment = f" /* {unit} */" if unit else ""
        lines.append(f"static const double {lower}_{name}{dims} ={comment}")
        lines.append(_c_array(values) + ";")

    strings("gait_ids", [g.gait_id for g in gaits], n_g)
    strings("output_names", list(library.model.output_names), n_o)
    doubles("incline_deg", np.array([g.incline_deg for g in gaits]), f"[{n_g}]", "deg")
    doubles("speed_mps", np.array([g.speed_mps for g in gaits]), f"[{n_g}]", "m/s")
    doubles("step_duration_s", np.array([g.step_duration_s for g in gaits]), f"[{n_g}]", "s")
    phase = ", ".join("1" if g.phase is Phase.STATE else "0" for g in gaits)
    lines.append(f"static const int {lower}_phase_is_state[{n_g}] = {{{phase}}};")
    verified = ", ".join("1" if g.verified else "0" for g in gaits)
    lines.append(f"static const int {lower}_verified[{n_g}] = {{{verified}}};")
    stance = ",\n    ".join(
        "{" + ", ".join("1" if d.stance.value == "left" else "0" for d in g.domains) + "}"
        for g in gaits
    )
    lines.append(f"static const int {lower}_stance_is_left[{n_g}][{n_d}] = {{\n    {stance}\n}};")
    alpha = np.array([[d.alpha for d in g.domains] for g in gaits])
    doubles("alpha", alpha, f"[{n_g}][{n_d}][{n_o}][{n_c}]", "output units")
    counts = ",\n    ".join(
        "{" + ", ".join(str(int(c)) for c in row) + "}" for row in alip["n_samples"]
    )
    lines.append(f"static const int {lower}_alip_n_samples[{n_g}][{n_d}] = {{\n    {counts}\n}};")
    for name in ["t_s", *names]:
        doubles(f"alip_{_c_identifier(name)}", alip[name], f"[{n_g}][{n_d}][{n_s}]")
    lines += ["", f"#endif /* {guard} */", ""]
    Path(out).write_text("\n".join(lines), encoding="ascii")
    return Path(out)


def export_library(
    path: Path | str, format: ExportFormat | str = ExportFormat.JSON, out: Path | str | None = None
) -> Path:
    """Exports a library file for a C/C++ or MATLAB/Simulink controller.

    Args:
        path: The library file.
        format: ``"json"``, ``"mat"`` or ``"c-header"``.
        out: The file to write; the library's name with ``.json``, ``.mat`` or ``.h`` by
            default, next to it.

    Returns:
        The file written.

    Raises:
        LibraryFileError: The library cannot be read.
        ExportError: The format cannot hold this library (e.g. gaits of different degrees in
            an array format), or the file cannot be written.
        ValueError: Unknown format.
    """
    try:
        fmt = ExportFormat(format)
    except ValueError as err:
        allowed = ", ".join(f.value for f in ExportFormat)
        raise ExportError(f"unknown export format {format!r}; expected one of {allowed}") from err
    library = GaitLibrary.open(path)
    if len(library) == 0:
        raise ExportError(f"{path}: the library holds no gait; nothing to export")
    out = Path(out) if out is not None else Path(path).with_suffix(fmt.suffix)
    writer = {
        ExportFormat.JSON: write_json,
        ExportFormat.MAT: write_mat,
        ExportFormat.C_HEADER: write_c_header,
    }[fmt]
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        return writer(library, out)
    except OSError as err:
        raise ExportError(f"{out}: cannot write the export: {err}") from err

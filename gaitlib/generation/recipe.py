"""Recipes: TOML files that name the gaits of a library and their settings.

A recipe has an optional ``name`` and ``description``, a ``[defaults]`` table of
:class:`~gaitlib.optimization.spec.GaitSpec` fields (``[defaults.weights]`` and
``[defaults.solver]`` for the nested ones), and gaits given as explicit ``[[gait]]`` entries, a
``[grid]`` of inclines × speeds, or both. ``docs/recipes.md`` documents the format.

Everything is checked before anything is solved: an unknown key, a value outside its range, an
empty grid or two gaits at one point raise :class:`RecipeError` naming the file, the key and,
when it can be found in the text, the line.

Only :mod:`gaitlib.optimization.spec` (plain dataclasses) is imported: checking a recipe loads
no solver.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from dataclasses import fields as dataclass_fields
from pathlib import Path
from typing import Any

import numpy as np

from gaitlib.errors import ConfigError, GaitlibError
from gaitlib.library.records import POINT_TOLERANCE
from gaitlib.library.schema import check_name, default_gait_id
from gaitlib.optimization.spec import (
    CostWeights,
    GaitSpec,
    PhaseKind,
    SolverOptions,
    Transcription,
)

TOP_LEVEL_KEYS = ("name", "description", "defaults", "gait", "grid")
GAIT_KEYS = ("id", "incline_deg", "speed_mps", "overrides")
GRID_KEYS = ("incline_deg", "speed_mps", "overrides")
RANGE_KEYS = ("start", "stop", "step")
NESTED_SPEC_TABLES = ("weights", "solver")

IGNORED_IN_SETTINGS_HASH = ("solver.print_level",)
"""Settings that do not change the gait (how verbose IPOPT is) and so do not force a re-solve."""


class RecipeError(GaitlibError, ValueError):
    """A recipe file is unreadable or invalid; nothing was solved.

    Attributes:
        path: The recipe file (``None`` for a recipe given as text).
        key: The offending key, dotted (``"defaults.nodes"``, ``"gait[2].speed_mps"``), if any.
        line: 1-based line of the key in the file, if it could be found.
        reason: What is wrong, in words.
    """

    def __init__(
        self,
        reason: str,
        *,
        path: Path | str | None = None,
        key: str | None = None,
        line: int | None = None,
    ) -> None:
        self.path = Path(path) if path is not None else None
        self.key = key
        self.line = line
        self.reason = reason
        where = str(self.path) if self.path is not None else "<recipe>"
        if line is not None:
            where += f":{line}"
        if key is not None:
            where += f" [{key}]"
        super().__init__(f"{where}: {reason}")


@dataclass(frozen=True)
class RecipeGait:
    """One gait a recipe asks for.

    Attributes:
        gait_id: Library id (the recipe's ``id``, else
            :func:`~gaitlib.library.schema.default_gait_id`).
        spec: The validated specification (defaults, then grid or entry overrides).
        source: Where it came from, e.g. ``"gait[1]"`` or ``"grid"``.
    """

    gait_id: str
    spec: GaitSpec
    source: str

    @property
    def point(self) -> tuple[float, float]:
        """``(incline_deg, speed_mps)``."""
        return (float(self.spec.incline_deg), float(self.spec.speed_mps))

    @property
    def settings_sha256(self) -> str:
        """Hash of the settings that define the gait, see :func:`settings_sha256`."""
        return settings_sha256(self.spec.settings())


@dataclass(frozen=True)
class Recipe:
    """A parsed, validated recipe.

    Attributes:
        gaits: The gaits in recipe order (explicit entries first, then the grid).
        name: The recipe's ``name`` (the file stem by default).
        description: The recipe's ``description``.
        text: The TOML text as read, stored in the library's provenance.
        path: The file read, or ``None``.
    """

    gaits: tuple[RecipeGait, ...]
    name: str
    description: str
    text: str
    path: Path | None = None

    @property
    def sha256(self) -> str:
        """See :func:`recipe_sha256`."""
        return recipe_sha256(self)


def settings_sha256(settings: Mapping[str, object]) -> str:
    """SHA-256 of a gait's settings in canonical form, for deciding whether to re-solve.

    Numbers are compared as floats, arrays as lists of floats; keys in
    :data:`IGNORED_IN_SETTINGS_HASH` are left out. Stored settings read back from a library
    file (NumPy scalars and arrays) hash like the :meth:`GaitSpec.settings` they came from.
    """
    canonical = {
        key: _canonical(value)
        for key, value in settings.items()
        if key not in IGNORED_IN_SETTINGS_HASH
    }
    text = json.dumps(canonical, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _canonical(value: object) -> object:
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | float | np.integer | np.floating):
        return float(value)
    if isinstance(value, str):
        return value
    return [_canonical(v) for v in np.asarray(value).ravel().tolist()]


def recipe_sha256(recipe: Recipe) -> str:
    """SHA-256 of the normalized recipe: the ids and full settings of its gaits, in order.

    Comments, formatting, the order of keys and whether a gait came from the grid or an entry do
    not change the hash; any setting of any gait does.
    """
    items = [[g.gait_id, g.settings_sha256] for g in recipe.gaits]
    return hashlib.sha256(json.dumps(items).encode()).hexdigest()


def load_recipe(path: Path | str) -> Recipe:
    """Reads and validates a recipe file.

    Raises:
        RecipeError: The file is missing, is not TOML, or is invalid (the message names the
            key and line).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise RecipeError(f"cannot read the recipe: {err}", path=path) from err
    return parse_recipe(text, path=path)


def parse_recipe(text: str, *, path: Path | str | None = None) -> Recipe:
    """Parses and validates recipe text (``path`` only names the file in errors).

    Raises:
        RecipeError: The text is not TOML or the recipe is invalid.
    """
    locate = _Locator(text, path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise RecipeError(f"not valid TOML: {err}", path=path) from err
    locate.unknown(data, TOP_LEVEL_KEYS, "")
    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict):
        raise locate.error("a table of GaitSpec fields", "defaults")
    _check_spec_keys(defaults, "defaults", locate)

    gaits: list[RecipeGait] = []
    entries = data.get("gait", [])
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise locate.error("an array of tables, written [[gait]]", "gait")
    for k, entry in enumerate(entries):
        where = f"gait[{k}]"
        locate.unknown(entry, (*GAIT_KEYS, *_spec_field_names()), where)
        for key in ("incline_deg", "speed_mps"):
            if key not in entry and key not in defaults:
                raise locate.error(f"missing; give {key} in the entry or in [defaults]", where, key)
        overrides = {k2: v for k2, v in entry.items() if k2 not in GAIT_KEYS}
        _check_spec_keys(overrides, where, locate)
        explicit = entry.get("overrides", {})
        if not isinstance(explicit, dict):
            raise locate.error("a table of GaitSpec fields", f"{where}.overrides")
        _check_spec_keys(explicit, f"{where}.overrides", locate)
        point = {key: entry[key] for key in ("incline_deg", "speed_mps") if key in entry}
        fields = _merge(defaults, overrides, explicit, point)
        spec = _spec(fields, where, locate, where)
        gait_id = entry.get("id")
        if gait_id is None:
            gait_id = default_gait_id(spec.incline_deg, spec.speed_mps)
        else:
            try:
                check_name(f"{where}.id", gait_id)
            except ConfigError as err:
                raise locate.error(str(err.allowed), where, "id") from err
        gaits.append(RecipeGait(gait_id, spec, where))

    if "grid" in data:
        gaits.extend(_grid_gaits(data["grid"], defaults, locate))
    if not gaits:
        raise RecipeError(
            "the recipe names no gait; add [[gait]] entries or a [grid]", path=path, key="gait"
        )
    _check_distinct(gaits, locate)
    name = data.get("name", Path(path).stem if path is not None else "recipe")
    description = data.get("description", "")
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            raise locate.error("a string", key)
    return Recipe(tuple(gaits), name, description, text, Path(path) if path else None)


def _grid_gaits(grid: object, defaults: dict, locate: _Locator) -> list[RecipeGait]:
    if not isinstance(grid, dict):
        raise locate.error("a table with incline_deg and speed_mps", "grid")
    locate.unknown(grid, GRID_KEYS, "grid")
    overrides = grid.get("overrides", {})
    if not isinstance(overrides, dict):
        raise locate.error("a table of GaitSpec fields", "grid.overrides")
    _check_spec_keys(overrides, "grid.overrides", locate)
    axes = {}
    for key in ("incline_deg", "speed_mps"):
        if key not in grid:
            raise locate.error("missing; give a list or {start, stop, step}", "grid", key)
        axes[key] = _axis(grid[key], f"grid.{key}", locate)
    gaits = []
    for incline in axes["incline_deg"]:
        for speed in axes["speed_mps"]:
            point = {"incline_deg": incline, "speed_mps": speed}
            where = f"grid (incline_deg = {incline:g}, speed_mps = {speed:g})"
            spec = _spec(_merge(defaults, overrides, point), where, locate, "grid")
            gaits.append(RecipeGait(default_gait_id(incline, speed), spec, "grid"))
    return gaits


def _axis(value: object, key: str, locate: _Locator) -> list[float]:
    """The values of one grid axis: a list, or an inclusive ``{start, stop, step}`` range."""
    if isinstance(value, list):
        if not value:
            raise locate.error("an empty list: the grid would hold no gait", key)
        if not all(_is_number(v) for v in value):
            raise locate.error(f"a list of numbers, found {value!r}", key)
        return [float(v) for v in value]
    if not isinstance(value, dict):
        raise locate.error(f"a list or {{start, stop, step}}, found {value!r}", key)
    locate.unknown(value, RANGE_KEYS, key)
    missing = [k for k in RANGE_KEYS if k not in value]
    if missing:
        raise locate.error(f"missing {', '.join(missing)} of {{start, stop, step}}", key)
    start, stop, step = (value[k] for k in RANGE_KEYS)
    if not all(_is_number(v) for v in (start, stop, step)):
        raise locate.error("start, stop and step must be numbers", key)
    if step <= 0:
        raise locate.error(f"step = {step!r}; expected step > 0", key, "step")
    if stop < start:
        raise locate.error(f"stop = {stop!r} < start = {start!r}: the grid is empty", key)
    count = math.floor((stop - start) / step + 1e-9) + 1
    return [round(start + i * step, 10) for i in range(count)]


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _merge(*tables: Mapping[str, Any]) -> dict[str, Any]:
    """Later tables win; the nested ``weights``/``solver`` tables merge key by key."""
    out: dict[str, Any] = {}
    for table in tables:
        for key, value in table.items():
            if key in NESTED_SPEC_TABLES and isinstance(value, dict):
                out[key] = {**out.get(key, {}), **value}
            else:
                out[key] = value
    return out


def _spec_field_names() -> tuple[str, ...]:
    return tuple(f.name for f in dataclass_fields(GaitSpec))


def _nested_field_names(table: str) -> tuple[str, ...]:
    cls = {"weights": CostWeights, "solver": SolverOptions}[table]
    return tuple(f.name for f in dataclass_fields(cls))


def _check_spec_keys(table: Mapping[str, Any], where: str, locate: _Locator) -> None:
    locate.unknown(table, _spec_field_names(), where)
    for nested in NESTED_SPEC_TABLES:
        if nested in table:
            if not isinstance(table[nested], dict):
                raise locate.error("a table", f"{where}.{nested}")
            locate.unknown(table[nested], _nested_field_names(nested), f"{where}.{nested}")


def _spec(fields: dict[str, Any], where: str, locate: _Locator, section: str) -> GaitSpec:
    """Builds the GaitSpec, turning its ConfigError into a RecipeError naming the gait.

    ``where`` names the gait in the message, ``section`` (``"gait[2]"``, ``"grid"``) prefixes the
    key.
    """
    kwargs = dict(fields)
    try:
        if "weights" in kwargs:
            kwargs["weights"] = CostWeights(**kwargs["weights"])
        if "solver" in kwargs:
            kwargs["solver"] = SolverOptions(**kwargs["solver"])
        for key, enum in (("phase", PhaseKind), ("transcription", Transcription)):
            if key in kwargs:
                allowed = ", ".join(repr(e.value) for e in enum)
                try:
                    kwargs[key] = enum(kwargs[key])
                except ValueError as err:
                    raise ConfigError(key, kwargs[key], f"one of {allowed}") from err
        for key, value in kwargs.items():
            if isinstance(value, list):
                kwargs[key] = tuple(value)
        return GaitSpec(**kwargs)
    except ConfigError as err:
        raise locate.error(
            f"{where}: {err}", section, err.field.split(".")[-1], key_path=f"{section}.{err.field}"
        ) from err
    except TypeError as err:  # a wrongly typed nested table, e.g. weights = 3
        raise locate.error(f"{where}: {err}", section) from err


def _check_distinct(gaits: Sequence[RecipeGait], locate: _Locator) -> None:
    for i, a in enumerate(gaits):
        for b in gaits[:i]:
            if all(abs(x - y) <= POINT_TOLERANCE for x, y in zip(a.point, b.point, strict=True)):
                raise locate.error(
                    f"duplicate point (incline_deg = {a.point[0]:g}, speed_mps = {a.point[1]:g}) "
                    f"in {b.source} and {a.source}; a library holds one gait per point",
                    "incline_deg",
                    key_path=f"{a.source}.incline_deg",
                )
    ids: dict[str, RecipeGait] = {}
    for gait in gaits:
        if gait.gait_id in ids:
            first = ids[gait.gait_id]
            raise locate.error(
                f"duplicate gait id {gait.gait_id!r} ({first.source} and {gait.source})",
                "id",
                key_path=f"{gait.source}.id",
            )
        ids[gait.gait_id] = gait


class _Locator:
    """Builds RecipeErrors with the line of a key (tomllib reports none, so search the text)."""

    def __init__(self, text: str, path: Path | str | None) -> None:
        self.lines = text.splitlines()
        self.path = path

    def section_start(self, where: str | None) -> int:
        """0-based index of the line opening the table ``where`` names (0 if not found)."""
        if not where:
            return 0
        head = where.split(".")[0]
        match = re.fullmatch(r"gait\[(\d+)\].*", where)
        if match:
            wanted, seen = int(match.group(1)), -1
            for number, line in enumerate(self.lines):
                if re.match(r"^\s*\[\[\s*gait\s*\]\]", line):
                    seen += 1
                    if seen == wanted:
                        return number
            return 0
        for number, line in enumerate(self.lines):
            if re.match(rf"^\s*\[\s*{re.escape(head)}[\].]", line):
                return number
        return 0

    def line_of(self, key: str | None, start: int = 0) -> int | None:
        if not key:
            return None
        bare = re.escape(key)
        patterns = (
            rf"^\s*(\"{bare}\"|'{bare}'|{bare})\s*=",  # key = value
            rf"^\s*\[+\s*([\w.]*\.)?{bare}\s*\]+",  # [table] or [[array]] or [a.key]
            rf"[{{,]\s*{bare}\s*=",  # inline table { key = ... }
        )
        for begin in (start, 0):
            for pattern in patterns:
                for number, line in enumerate(self.lines[begin:], start=begin + 1):
                    if re.search(pattern, line.split("#")[0]):
                        return number
        return None

    def error(
        self, reason: str, where: str | None, key: str | None = None, *, key_path: str | None = None
    ) -> RecipeError:
        """``where`` is the dotted table, ``key`` the key in it (searched for its line)."""
        search = key if key is not None else (where.split(".")[-1] if where else None)
        if search and "[" in search:
            search = search.split("[")[0]
        full = key_path or ".".join(p for p in (where, key) if p) or None
        line = self.line_of(search, self.section_start(full))
        return RecipeError(reason, path=self.path, key=full, line=line)

    def unknown(self, table: Mapping[str, Any], allowed: Sequence[str], where: str) -> None:
        for key in table:
            if key not in allowed:
                place = f"in [{where}]" if where else "at the top level"
                raise self.error(
                    f"unknown key {key!r} {place}; allowed: {', '.join(sorted(allowed))}",
                    where,
                    key,
                )

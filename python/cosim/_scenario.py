"""`Scenario`: a scenario file as data, to build a variant from a script.

The TOML is read and written by the master's own TOML library
(`cosim._native`); what it means is checked only by `cosim.check` and
`cosim.run`, exactly as for a file. Must never interpret keys itself beyond
the paths it moves when the file moves.
"""

from __future__ import annotations

import copy
import json
import math
import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Union

from . import _native

PathLike = Union[str, "os.PathLike[str]"]


def toml_value_text(v: Any) -> str:
    """A value as `--set UNIT.VAR=VALUE` takes it (booleans `true`/`false`, floats exactly)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    return str(v)


class Scenario:
    """A scenario: the TOML document as nested dicts and lists (`data`), with
    the file it came from (`path`; relative FMU and file paths in it are
    relative to that file's folder).

    `simulation`, `algorithm` and `output` are its tables, `units` its
    `[[unit]]` tables and `connections` its `[[connection]]` tables, each
    editable in place; `unit(name)` finds one unit. `set(...)` overrides
    parameters as `--set` does; `save(path)` writes the TOML (comments are not
    kept) with relative paths rewritten for the new folder.
    """

    def __init__(self, data: Dict[str, Any], path: Optional[PathLike] = None):
        self.data = data
        self.path = Path(path).resolve() if path is not None else None

    @classmethod
    def load(cls, path: PathLike) -> "Scenario":
        """Read a scenario file (TOML). Raises `ScenarioError` naming the file
        and line when it is not TOML; the keys are checked by `check` and `run`."""
        from ._run import ScenarioError

        p = Path(path)
        try:
            text = p.read_text()
        except OSError as e:
            raise ScenarioError(f"{p}: {e.strerror or e}") from None
        try:
            return cls(json.loads(_native.toml_to_json(text, str(p))), p)
        except ValueError as e:
            raise ScenarioError(str(e)) from None

    def copy(self) -> "Scenario":
        """An independent copy (same source folder)."""
        return Scenario(copy.deepcopy(self.data), self.path)

    def _table(self, key: str) -> Dict[str, Any]:
        return self.data.setdefault(key, {})

    @property
    def simulation(self) -> Dict[str, Any]:
        """The `[simulation]` table."""
        return self._table("simulation")

    @property
    def algorithm(self) -> Dict[str, Any]:
        """The `[algorithm]` table."""
        return self._table("algorithm")

    @property
    def output(self) -> Dict[str, Any]:
        """The `[output]` table."""
        return self._table("output")

    @property
    def units(self) -> List[Dict[str, Any]]:
        """The `[[unit]]` tables (name, fmu, parameters, ...)."""
        return self.data.setdefault("unit", [])

    @property
    def connections(self) -> List[Dict[str, Any]]:
        """The `[[connection]]` tables (from, to)."""
        return self.data.setdefault("connection", [])

    def unit(self, name: str) -> Dict[str, Any]:
        """The `[[unit]]` table of instance `name` (KeyError naming the instances there are)."""
        for u in self.units:
            if u.get("name") == name:
                return u
        raise KeyError(f"no unit `{name}` (units: {', '.join(str(u.get('name')) for u in self.units)})")

    def set(self, values: Optional[Dict[str, Any]] = None, **kw: Any) -> "Scenario":
        """Set parameters or input start values, `{"ring.height": 0.004}` (or
        `set(ring__height=0.004)`, `__` for the dot), into the units'
        `[unit.parameters]`, as `--set` would. Returns the scenario."""
        items = dict(values or {})
        items.update({k.replace("__", ".", 1): v for k, v in kw.items()})
        for target, value in items.items():
            inst, sep, var = target.partition(".")
            if not sep or not var:
                raise KeyError(f"{target!r}: expected UNIT.VAR")
            self.unit(inst).setdefault("parameters", {})[var] = value
        return self

    def _moved(self, value: str, dest: Path, fmu: bool) -> str:
        """A relative path of this scenario, relative to `dest` instead (an FMU
        always; a string parameter only when it names a file, as the master
        resolves them)."""
        if self.path is None or os.path.isabs(value) or not value:
            return value
        src = self.path.parent / value
        if not fmu and not src.is_file():
            return value
        return os.path.relpath(src.resolve() if src.exists() else src, dest.parent.resolve())

    def save(self, path: PathLike) -> Path:
        """Write the scenario to `path` (TOML), relative FMU and file paths
        rewritten to stay right from the new folder. Returns the path; the
        scenario now lives there."""
        dest = Path(path)
        data = copy.deepcopy(self.data)
        for u in data.get("unit", []):
            if isinstance(u.get("fmu"), str):
                u["fmu"] = self._moved(u["fmu"], dest, True)
            for k, v in u.get("parameters", {}).items():
                if isinstance(v, str):
                    u["parameters"][k] = self._moved(v, dest, False)
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_text(_native.json_to_toml(json.dumps(data)))
        self.data, self.path = data, dest.resolve()
        return dest

    def __repr__(self) -> str:
        names = ", ".join(str(u.get("name")) for u in self.units)
        return f"<cosim.Scenario {self.path or '(not saved)'}: units {names}>"

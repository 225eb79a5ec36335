"""Runs: `run`, `check`, `inspect`, the `Run` they return and the errors they raise.

A run is the master's library in this process (`cosim._native`): the same
code as `cosim run`, writing the same run folder (`results.csv`,
`summary.json`, the report). Nothing here steps a simulation itself.
"""

from __future__ import annotations

import csv
import json
import os
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, Optional, Union

from . import _native
from ._commands import host_command

PathLike = Union[str, "os.PathLike[str]"]


class CosimError(Exception):
    """Base of the errors of this package."""


class ScenarioError(CosimError, ValueError):
    """Bad input, the command line's exit code 2: the message names the file,
    the line or the variable at fault (an FMU that cannot be instantiated is
    bad input too). `run` is the run folder when the run had started."""

    exit_code = 2

    def __init__(self, message: str, run: Optional["Run"] = None):
        super().__init__(message)
        self.message = message
        self.run = run


class SimulationError(CosimError, RuntimeError):
    """The simulation failed after it started (exit code 1). `run` holds what
    was computed up to the failure; `run.summary["failure"]` says what failed,
    where and when."""

    exit_code = 1

    def __init__(self, message: str, run: "Run"):
        super().__init__(message)
        self.message = message
        self.run = run


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (KeyboardInterrupt) ended the run at its next communication
    point: `run` holds the partial results (status "interrupted", the
    command line's exit code 130)."""

    exit_code = 130

    def __init__(self, run: "Run"):
        super().__init__(f"interrupted: results up to t = {run.summary.get('stop_time')} s in {run.out}")
        self.run = run


def _parse(kind: str) -> Callable[[str], Any]:
    if kind == "Real" or kind.startswith("Float"):
        return float
    if kind == "Boolean":
        return lambda s: s not in ("0", "false")
    if kind in ("String", "Binary"):
        return str

    def integer(s: str) -> int:
        try:
            return int(s)
        except ValueError:
            return int(float(s))

    return integer


def _dtype(kind: str) -> Any:
    import numpy as np

    if kind == "Real" or kind.startswith("Float"):
        return np.float64
    if kind == "Boolean":
        return np.bool_
    if kind in ("String", "Binary"):
        return np.str_
    if kind == "UInt64":
        return np.uint64
    return np.int64


class Results(Mapping):
    """`results.csv` as numpy arrays, by column: "time" and every recorded
    "instance.variable" (float64 for reals, int64 for integers and
    enumerations, bool for booleans, str for strings). Read on first use."""

    def __init__(self, path: Path, types: Dict[str, str]):
        self._path = path
        self._types = types
        self._columns: Optional[Dict[str, Any]] = None

    def _load(self) -> Dict[str, Any]:
        if self._columns is None:
            import numpy as np

            with open(self._path, newline="") as f:
                rows = csv.reader(f)
                header = next(rows, [])
                values: list = [[] for _ in header]
                kinds = ["Real"] + [self._types.get(n, "Real") for n in header[1:]]
                parsers = [_parse(k) for k in kinds]
                for row in rows:
                    for k, cell in enumerate(row):
                        values[k].append(parsers[k](cell))
            self._columns = {n: np.array(v, dtype=_dtype(k)) for n, v, k in zip(header, values, kinds)}
        return self._columns

    def __getitem__(self, key: str) -> Any:
        cols = self._load()
        if key not in cols:
            raise KeyError(f"{key!r}: not a column of {self._path} (columns: {', '.join(cols)})")
        return cols[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._load())

    def __len__(self) -> int:
        return len(self._load())


class Run:
    """A run folder: what `cosim run` wrote there, read lazily.

    `out` the folder, `summary` its `summary.json` as a dict, `status`
    ("completed", "terminated", "failed", "interrupted"), `results` the
    recorded values, `engine` the engine section of the summary (engine runs
    only), `exit_code` as the command line's. A folder `run` made itself
    (`out=None`) is removed when the `Run` is garbage collected.
    """

    def __init__(self, out: PathLike, exit_code: Optional[int] = None, _tmp: Optional[tempfile.TemporaryDirectory] = None):
        self.out = Path(out)
        self._tmp = _tmp
        self._summary: Optional[dict] = None
        self._results: Optional[Results] = None
        self.exit_code = exit_code

    @classmethod
    def load(cls, out: PathLike) -> "Run":
        """The run in folder `out` (written by `cosim run`, `cosim.run` or a sweep point)."""
        if not (Path(out) / "summary.json").is_file():
            raise FileNotFoundError(f"{out}: no summary.json (not a run folder)")
        return cls(out)

    @property
    def summary(self) -> dict:
        """`summary.json` as a dict."""
        if self._summary is None:
            with open(self.out / "summary.json") as f:
                self._summary = json.load(f)
        return self._summary

    @property
    def status(self) -> str:
        """How the run ended: "completed", "terminated", "failed" or "interrupted"."""
        return self.summary["status"]

    @property
    def engine(self) -> Optional[dict]:
        """The engine section of the summary (tribology metrics), when the run is an engine run."""
        return self.summary.get("engine")

    @property
    def results(self) -> Results:
        """The recorded values as numpy arrays, by "time" and "instance.variable"."""
        if self._results is None:
            r = self.summary.get("results", {})
            types = dict(zip(r.get("columns", []), r.get("types", [])))
            self._results = Results(self.out / r.get("file", "results.csv"), types)
        return self._results

    def to_pandas(self) -> Any:
        """The results as a pandas DataFrame indexed by time (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("Run.to_pandas() needs pandas: pip install pandas") from e
        df = pd.DataFrame({k: v for k, v in self.results.items()})
        return df.set_index("time")

    def __repr__(self) -> str:
        try:
            return f"<cosim.Run {self.status} t = {self.summary.get('stop_time')} s, {self.summary.get('macro_steps')} macro steps, in {self.out}>"
        except OSError:
            return f"<cosim.Run in {self.out} (no summary.json)>"


def _scenario_path(scenario: Any, folder: Path) -> Path:
    """A scenario file for the native side: the path given, or a `Scenario` saved into `folder`."""
    from ._scenario import Scenario

    if isinstance(scenario, Scenario):
        return scenario.copy().save(folder / "scenario.toml")
    return Path(os.fspath(scenario))


def _set_args(set: Optional[Mapping[str, Any]]) -> list:
    from ._scenario import toml_value_text

    return [f"{k}={toml_value_text(v)}" for k, v in (set or {}).items()]


def _progress_bar(enabled: Optional[bool]) -> Any:
    """A tqdm bar when tqdm is installed and stderr is a terminal (or a notebook), else None."""
    if enabled is False:
        return None
    try:
        if enabled is None and not sys.stderr.isatty() and "ipykernel" not in sys.modules:
            return None
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=1000, unit="‰", bar_format="{l_bar}{bar}| {postfix} [{elapsed}<{remaining}]", leave=False)


def run(
    scenario: Any,
    out: Optional[PathLike] = None,
    set: Optional[Mapping[str, Any]] = None,
    stop: Optional[float] = None,
    isolate_all: bool = False,
    *,
    report: bool = True,
    progress: Optional[bool] = None,
) -> Run:
    """Run a scenario as `cosim run` does, in this process.

    `scenario`: a `.toml`, `.ssp` or `.ssd` path, or a `cosim.Scenario`.
    `out`: the run folder (None: a temporary one, kept while the `Run` lives).
    `set`: overrides `{"unit.variable": value}` (`--set`); `stop`: the stop
    time in seconds (`--stop`); `isolate_all`: every unit in its own host
    process (`--isolate-all`). `report`: write the plots and report as the
    command line does. `progress`: a tqdm bar (None: when on a terminal or in
    a notebook and tqdm is installed).

    Raises `ScenarioError` (bad input, exit 2), `SimulationError` (failed
    after it started, exit 1; `.run` has the partial results) and
    `Interrupted` (Ctrl-C; `.run` has the partial results).
    """
    tmp = tempfile.TemporaryDirectory(prefix="cosim-run-") if out is None else None
    folder = Path(tmp.name) if tmp is not None else Path(os.fspath(out))
    folder.mkdir(parents=True, exist_ok=True)
    path = _scenario_path(scenario, folder)
    bar = _progress_bar(progress)

    def moved(t: float, share: Optional[float]) -> None:
        if bar is not None and share is not None:
            bar.n = int(max(0.0, min(1.0, share)) * 1000)
            bar.set_postfix_str(f"t = {t:.6f} s", refresh=True)

    try:
        answer = json.loads(_native.run(str(path), str(folder), _set_args(set), stop, isolate_all, host_command(), report, moved if bar is not None else None))
    finally:
        if bar is not None:
            bar.close()
    code = answer["exit_code"]
    if answer["stage"] == "load":
        raise ScenarioError(answer["error"])
    if answer.get("returned_early"):
        # A second Ctrl-C: the run ends at its next communication point in the background.
        raise KeyboardInterrupt(f"cosim.run: not waiting for the interrupted run to end (it writes into {folder})")
    r = Run(folder, code, tmp)
    if answer.get("interrupted"):
        raise Interrupted(r)
    if code == 2:
        raise ScenarioError(answer.get("error") or "bad input", r)
    if code != 0:
        raise SimulationError(answer.get("error") or f"the run failed (exit code {code})", r)
    return r


class Plan(dict):
    """The plan `cosim check` prints, as a dict: "units", "connections",
    "propagation_order", "loops", "gauss_seidel_order", "couplings",
    "recorded", "algorithm", "warnings" and "text" (the printed plan)."""

    def __str__(self) -> str:
        return self.get("text", "")


def check(scenario: Any, set: Optional[Mapping[str, Any]] = None, isolate_all: bool = False) -> Plan:
    """Check a scenario as `cosim check` does (every unit instantiated and
    initialized, nothing stepped) and return its plan. Raises `ScenarioError`
    with the message `cosim check` prints (exit 2), or `CosimError` when
    initialization fails for another reason (exit 1)."""
    with tempfile.TemporaryDirectory(prefix="cosim-check-") as d:
        path = _scenario_path(scenario, Path(d))
        answer = json.loads(_native.check(str(path), _set_args(set), isolate_all, host_command()))
    if not answer["ok"]:
        if answer["exit_code"] == 2:
            raise ScenarioError(answer["error"])
        raise CosimError(answer["error"])
    del answer["ok"], answer["exit_code"]
    return Plan(answer)


def inspect(fmu: PathLike) -> dict:
    """An FMU's description, as `cosim inspect` lists it: "model_name",
    "fmi_version", "guid", "description", "co_simulation" and
    "model_exchange" (capabilities, or None), "warnings" and "variables"
    (each with name, causality, variability, type, unit, start, description).
    Raises `ScenarioError` when the FMU cannot be read."""
    try:
        return json.loads(_native.inspect(os.fspath(fmu)))
    except ValueError as e:
        raise ScenarioError(str(e)) from None

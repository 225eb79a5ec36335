"""`sweep`: a design study, as `cosim sweep` runs it (the package's `cosim`
command, a process of its own that starts one `cosim run` per point), and the
`Study` it leaves: its points, their state and their results, read lazily
from the study folder. Must never run a point in this process (a failing or
crashing point never takes the others, or Python, down).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Dict, List, Optional, Union

from ._commands import cosim_command
from ._run import Run, ScenarioError, SimulationError, _progress_bar, _scenario_path, _set_args
from ._scenario import toml_value_text

PathLike = Union[str, "os.PathLike[str]"]


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C ended a sweep: the running points ended at their next
    communication point with partial results, no new point started; `study`
    is the study as it stands (aggregated, the stopped points "interrupted")."""

    def __init__(self, study: "Study"):
        super().__init__(f"sweep interrupted: {study.out}")
        self.study = study


class Point:
    """One point of a study: `index`, `label` (its folder name), `settings`
    (its `UNIT.VAR=value` list), `dir`, `state` ("ok", "failed",
    "interrupted", "not run"), `exit_code`, `error`; `run` its run folder as a
    `Run` (read when first used)."""

    def __init__(self, entry: Dict[str, Any]):
        self.index: int = entry.get("index", 0)
        self.label: str = entry["label"]
        self.settings: List[str] = list(entry.get("settings", []))
        self.dir = Path(entry["dir"])
        self.state: str = entry.get("state", "not run")
        self.exit_code: int = entry.get("exit_code", -1)
        self.error: Optional[str] = entry.get("error")

    @property
    def run(self) -> Run:
        """The point's run folder (FileNotFoundError when it never ran)."""
        return Run.load(self.dir)

    @property
    def results(self) -> Any:
        """The point's recorded values (`Run.results`)."""
        return self.run.results

    def __repr__(self) -> str:
        return f"<cosim.Point {self.index} {self.label}: {self.state}>"


class Study:
    """A design study folder: `out`, `manifest` (study.json), `points`
    (each a `Point`), `summary` (sweep.json, once the study has been
    aggregated), `exit_code` of the `cosim sweep` that ran it."""

    def __init__(self, out: PathLike, exit_code: Optional[int] = None):
        self.out = Path(out)
        self.exit_code = exit_code
        with open(self.out / "study.json") as f:
            self.manifest: Dict[str, Any] = json.load(f)
        sweep_json = self.out / "sweep.json"
        self.summary: Optional[Dict[str, Any]] = json.loads(sweep_json.read_text()) if sweep_json.is_file() else None
        done = {p["label"]: p for p in (self.summary or {}).get("points", [])}
        self.points: List[Point] = []
        for spec in self.manifest.get("points", []):
            entry = dict(done.get(spec["label"], {}))
            entry.setdefault("label", spec["label"])
            entry.setdefault("settings", spec.get("settings", []))
            entry.setdefault("dir", str(self.out / spec["label"]))
            entry["index"] = spec.get("index", len(self.points))
            self.points.append(Point(entry))

    @classmethod
    def load(cls, out: PathLike) -> "Study":
        """The study in folder `out`."""
        return cls(out)

    def __len__(self) -> int:
        return len(self.points)

    def __getitem__(self, i: int) -> Point:
        return self.points[i]

    def __repr__(self) -> str:
        states: Dict[str, int] = {}
        for p in self.points:
            states[p.state] = states.get(p.state, 0) + 1
        return f"<cosim.Study {self.out}: {len(self.points)} points, {states}>"


def _vary_arg(target: str, values: Any) -> str:
    """`--vary` text: a list of values, or a (lo, hi) range given as a tuple or "lo:hi"."""
    if isinstance(values, str):
        return f"{target}={values}"
    if isinstance(values, tuple) and len(values) == 2:
        return f"{target}={toml_value_text(values[0])}:{toml_value_text(values[1])}"
    if isinstance(values, Sequence):
        return f"{target}=" + ",".join(toml_value_text(v) for v in values)
    raise TypeError(f"vary[{target!r}]: a list of values, a (lo, hi) range or text, not {type(values).__name__}")


def _points_done(out: Path) -> int:
    try:
        return sum(1 for d in out.iterdir() if (d / "exit_code").is_file())
    except OSError:
        return 0


def sweep(
    scenario: Any,
    vary: Mapping[str, Any],
    *,
    out: Optional[PathLike] = None,
    backend: str = "local",
    jobs: Optional[int] = None,
    samples: Optional[int] = None,
    design: str = "lhs",
    seed: int = 1,
    set: Optional[Mapping[str, Any]] = None,
    stop: Optional[float] = None,
    isolate_all: bool = False,
    wait: bool = True,
    progress: Optional[bool] = None,
) -> Study:
    """Run a design study as `cosim sweep` does and return it.

    `vary`: `{"UNIT.VAR": [v1, v2, ...]}` (every combination of the lists) or
    `{"UNIT.VAR": (lo, hi)}` (a range, sampled `samples` times by `design`,
    "lhs" or "sobol", with `seed`). `out`: the study folder (None: a new
    temporary folder, left in place). `backend`: "local" (this machine, `jobs`
    parallel runs) or "slurm" (one job array; with `wait` the call blocks
    until the study has ended). `set`, `stop`, `isolate_all` apply to every point.

    Raises `ScenarioError` when the study is refused before anything runs
    (exit 2), `SweepInterrupted` on Ctrl-C (running points end at their
    next communication point; `.study` is the study), and
    `SimulationError` only when the sweep itself fails; failed points are
    points with `state == "failed"`, not an exception.
    """
    if backend not in ("local", "slurm"):
        raise ScenarioError(f"backend = {backend!r}: expected \"local\" or \"slurm\"")
    folder = Path(os.fspath(out)) if out is not None else Path(tempfile.mkdtemp(prefix="cosim-sweep-"))
    folder.mkdir(parents=True, exist_ok=True)
    path = _scenario_path(scenario, folder)
    argv = [cosim_command(), "sweep", str(path), "--out", str(folder), "--backend", backend, "--design", design, "--seed", str(seed)]
    for target, values in vary.items():
        argv += ["--vary", _vary_arg(target, values)]
    for s in _set_args(set):
        argv += ["--set", s]
    if stop is not None:
        argv += ["--stop", toml_value_text(float(stop))]
    if jobs is not None:
        argv += ["--jobs", str(jobs)]
    if samples is not None:
        argv += ["--samples", str(samples)]
    if isolate_all:
        argv.append("--isolate-all")
    if wait and backend == "slurm":
        argv.append("--wait")
    # Its own session: a Ctrl-C at the terminal reaches Python, which passes it on once.
    child = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    lines: List[str] = []

    def echo() -> None:
        assert child.stderr is not None
        for line in child.stderr:
            lines.append(line)
            if progress is False or (progress is None and not sys.stderr.isatty()):
                continue
            sys.stderr.write(line)

    reader = threading.Thread(target=echo, daemon=True)
    reader.start()
    bar = _progress_bar(progress)
    interrupted = False
    while True:
        try:
            code = child.wait(timeout=0.2)
            break
        except subprocess.TimeoutExpired:
            if bar is not None and (folder / "study.json").is_file():
                n = len(json.loads((folder / "study.json").read_text()).get("points", [])) or 1
                bar.n = int(1000 * _points_done(folder) / n)
                bar.refresh()
        except KeyboardInterrupt:
            if interrupted:
                child.kill()
                raise
            interrupted = True
            child.send_signal(signal.SIGINT)
    reader.join(timeout=5)
    if bar is not None:
        bar.close()
    if child.stdout is not None:
        child.stdout.read()
    errors = [ln[len("error: "):].strip() for ln in lines if ln.startswith("error: ")]
    if code == 2:
        raise ScenarioError("; ".join(errors) or "".join(lines).strip() or "cosim sweep: bad input")
    if not (folder / "study.json").is_file():
        raise SimulationError("cosim sweep wrote no study.json: " + "".join(lines).strip(), Run(folder, code))
    study = Study(folder, code)
    if interrupted:
        raise SweepInterrupted(study)
    return study

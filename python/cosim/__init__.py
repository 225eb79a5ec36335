"""cosim: the co-simulation master from Python.

    import cosim
    r = cosim.run("scenarios/e6_1800rpm_coupled.toml")
    r.results["crank.omega"].mean()

`run` (a scenario in this process, as `cosim run`), `check` (its plan, as
`cosim check`), `inspect` (an FMU's variables and capabilities), `Scenario`
(a scenario file as data: load, edit, `set`, `save`), `sweep` (a design study,
as `cosim sweep`). Errors: `ScenarioError` (bad input, the command line's exit
code 2), `SimulationError` (failed after it started, exit 1, with the partial
`Run`), `Interrupted` (Ctrl-C, with the partial `Run`). The book's chapter
"Python" (book/src/how-to/python.md) shows each.
"""

from ._native import __version__
from ._run import CosimError, Interrupted, Plan, Results, Run, ScenarioError, SimulationError, check, inspect, run
from ._scenario import Scenario
from ._sweep import Point, Study, SweepInterrupted, sweep

__all__ = [
    "__version__",
    "run",
    "check",
    "inspect",
    "sweep",
    "Run",
    "Results",
    "Plan",
    "Scenario",
    "Study",
    "Point",
    "CosimError",
    "ScenarioError",
    "SimulationError",
    "Interrupted",
    "SweepInterrupted",
]

"""CVode (fmpy) on the Reference VanDerPol at mu = 1000, 0..1000 s, on output grids
of 1 s and 0.1 s, at tighter and tighter rtol: how close it gets to a CVode run at
rtol 1e-12, in units of 1e-6 of x0's scale (2), and with how many right-hand sides
(fmi2GetDerivatives calls), with fmpy's atol = rtol and with cosim's default
atol = 1e-3 rtol (both times each state's nominal).

Usage: .venv/bin/python scripts/cvode_van_der_pol.py PATH/TO/VanDerPol.fmu
(the table in book/src/explanation/model-exchange-solver.md)."""
import sys

import fmpy
import numpy as np
from fmpy import sundials

FACTOR = [1.0]
_init = sundials.CVodeSolver.__init__


def _init_scaled(self, *args, **kwargs):
    # fmpy sets atol = rtol * nominal: scale the nominals it reads to change the ratio,
    # and lift its 500 steps per output interval for the tight reference.
    get_nominals = kwargs["get_nominals"]

    def scaled(p, n):
        get_nominals(p, n)
        np.ctypeslib.as_array(p, (n,))[:] *= FACTOR[0]

    kwargs["get_nominals"] = scaled
    kwargs["maxNumSteps"] = 10**7
    _init(self, *args, **kwargs)


sundials.CVodeSolver.__init__ = _init_scaled


def run(fmu, rtol, grid, factor):
    FACTOR[0] = factor
    calls = [0]

    def log(msg):
        if "GetDerivatives" in str(msg):
            calls[0] += 1

    r = fmpy.simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", relative_tolerance=rtol,
                          stop_time=1000.0, output_interval=grid, start_values={"mu": 1000.0},
                          output=["x0"], fmi_call_logger=log)
    return r["x0"], calls[0]


def main():
    fmu = sys.argv[1]
    print("| grid s | CVode's atol | rtol | error (1e-6 of scale) | RHS |")
    print("|---|---|---|---|---|")
    for grid in [1.0, 0.1]:
        ref, _ = run(fmu, 1e-12, grid, 1e-3)
        for factor, name in [(1.0, "rtol (fmpy)"), (1e-3, "1e-3 rtol (cosim)")]:
            for rtol in [1e-6, 1e-7, 1e-8, 1e-9, 1e-10]:
                x, n = run(fmu, rtol, grid, factor)
                m = min(len(x), len(ref))
                err = np.max(np.abs(x[:m] - ref[:m])) / 2.0 / 1e-6
                print(f"| {grid:g} | {name} | {rtol:g} | {err:.2f} | {n} |", flush=True)


if __name__ == "__main__":
    main()

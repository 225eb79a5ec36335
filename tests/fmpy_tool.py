#!/usr/bin/env python3
"""fmpy as the independent FMI peer of the interoperability tests.

    fmpy_tool.py validate FMU
    fmpy_tool.py simulate FMU --stop T --step H --out CSV [--input CSV] [--output a,b] [--start name=value]... [--event-mode] [--early-return]
    fmpy_tool.py roundtrip FMU --step H --steps N [--set name=value]...
    fmpy_tool.py compare FMU_A FMU_B --step H --steps N [--set name=value]...

`validate` runs fmpy's own checks (model description schema and rules, then
fmpy.validation.validate_fmu) and prints VALID or the problems (exit 1).
`simulate` runs fmpy.simulate_fmu (co-simulation) with an input signal table
and writes every recorded column at full precision; `--event-mode` and
`--early-return` are fmpy's `use_event_mode` and `early_return_allowed` (FMI
3.0 co-simulation: fmpy then records a row after each step and another after
each event iteration, at the same time).
`roundtrip` drives the FMU through fmpy's FMU2Slave: a get/set FMU state
round trip and a serialize/deserialize round trip must continue
bit-identically, and two instances stepped interleaved with different inputs
must not influence each other. FMI 2.0 and FMI 3.0 FMUs alike (FMU2Slave or
FMU3Slave, by the model description's fmiVersion).
`compare` simulates two FMUs of the same unit (e.g. its FMI 2.0 and FMI 3.0
builds) with fmpy.simulate_fmu, the same start values and the same input
signals (each Real input set with --set varies as value * (1 + 0.2 sin(2 pi t
/ T)) over the run T = N H; other --set values are start values), and prints
IDENTICAL when every output column is the same, floats bit for bit.
"""
import time
import argparse
import os
import sys

import numpy as np
import fmpy
import fmpy.validation
from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave


def parse_assignments(items):
    values = {}
    for item in items or []:
        name, _, value = item.partition("=")
        if value in ("true", "false"):
            values[name] = value == "true"
        else:
            try:
                # An integer beyond 2^53 (an FMI 3.0 Int64 or UInt64) stays exact.
                values[name] = int(value) if value.lstrip("-").isdigit() and abs(int(value)) > 2**53 else float(value)
            except ValueError:
                values[name] = value
    return values


def cmd_validate(args):
    problems = []
    try:
        read_model_description(args.fmu, validate=True)
    except Exception as e:  # fmpy raises on schema or rule violations
        problems.append(f"model description: {e}")
    problems += list(fmpy.validation.validate_fmu(args.fmu))
    if problems:
        for p in problems:
            print("PROBLEM:", p)
        return 1
    print("VALID")
    return 0


def read_table(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [[float(c) for c in line.split(",")] for line in f if line.strip()]
    dtype = [(h, np.float64) for h in header]
    return np.array([tuple(r) for r in rows], dtype=dtype)


def element_names(name, shape):
    """`y[1]`, `A[1,2]`: the elements of an array, 1-based, row-major."""
    return [f"{name}[{','.join(str(i + 1) for i in idx)}]" for idx in np.ndindex(*shape)]


def array_start_values(fmu, values):
    """Start values of FMI 3.0 array elements (`x0[3]=1`) gathered into whole
    arrays (the other elements at their start values), as fmpy takes them."""
    md = read_model_description(fmu)
    arrays = {}
    out = {}
    for name, value in values.items():
        base, bracket, rest = name.partition("[")
        if not bracket:
            out[name] = value
            continue
        v = next(v for v in md.modelVariables if v.name == base)
        if base not in arrays:
            arrays[base] = np.array([float(x) for x in v.start.split()], dtype=np.float64).reshape(v.shape)
        idx = tuple(int(i) - 1 for i in rest.rstrip("]").split(","))
        arrays[base][idx] = float(value)
    out.update({k: a.ravel() for k, a in arrays.items()})
    return out


def field(x):
    """A recorded value as text: an integer exactly (FMI 3.0 Int64 and UInt64
    beyond 2^53 too), anything else as the shortest repr of its double."""
    if isinstance(x, (np.integer, int)) and not isinstance(x, (bool, np.bool_)):
        return str(int(x))
    return repr(float(x))


def cmd_simulate(args):
    inputs = read_table(args.input) if args.input else None
    output = args.output.split(",") if args.output else None
    # --me: fmpy's model-exchange run with CVode (SUNDIALS) to --rtol.
    extra = dict(solver="CVode", relative_tolerance=args.rtol) if args.me else {}
    if args.event_mode:
        extra["use_event_mode"] = True
    if args.early_return:
        extra["early_return_allowed"] = True
    if args.max_steps:
        # --max-steps: CVode's steps per output interval (fmpy's default 500 is too few
        # for a tight reference run across a stiff jump).
        from fmpy import sundials
        d = sundials.CVodeSolver.__init__.__defaults__
        sundials.CVodeSolver.__init__.__defaults__ = d[:-1] + (args.max_steps,)
    # --count-calls: count the FMI calls by name (a logger on every call: slower, so the
    # wall time printed is then not the one to compare).
    calls = {}
    if args.count_calls:
        def count(*a):
            name = str(a[-1]).split("(")[0].strip()
            calls[name] = calls.get(name, 0) + 1
        extra["fmi_call_logger"] = lambda msg: count(msg)
    t0 = time.perf_counter()
    result = fmpy.simulate_fmu(
        args.fmu,
        fmi_type="ModelExchange" if args.me else "CoSimulation",
        stop_time=args.stop,
        output_interval=args.step,
        input=inputs,
        output=output,
        start_values=array_start_values(args.fmu, parse_assignments(args.start)),
        **extra,
    )
    wall = time.perf_counter() - t0
    # An array output (FMI 3.0) is one column per element.
    columns = []
    for n in result.dtype.names:
        shape = result.dtype[n].shape
        if shape:
            columns += [(c, n, idx) for c, idx in zip(element_names(n, shape), np.ndindex(*shape))]
        else:
            columns.append((n, n, None))
    with open(args.out, "w") as f:
        f.write(",".join(c for c, _, _ in columns) + "\n")
        for row in result:
            f.write(",".join(field(row[n] if idx is None else row[n][idx]) for _, n, idx in columns) + "\n")
    print(f"wrote {len(result)} rows to {args.out} in {wall:.4f} s")
    if args.count_calls:
        import json
        print("CALLS " + json.dumps(calls))
    return 0


class Driver:
    """One FMU2Slave or FMU3Slave instance with typed access by variable name."""

    def __init__(self, md, unzipdir, name, sets):
        self.md = md
        self.fmi3 = md.fmiVersion.startswith("3")
        self.vars = {v.name: v for v in md.modelVariables}
        if self.fmi3:
            self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            self.fmu.instantiate()
            self.set(sets, parameters=True)
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            self.fmu.instantiate()
            self.fmu.setupExperiment(startTime=0.0)
            self.set(sets, parameters=True)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.set(sets, parameters=False)
        self.outputs = [v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")]
        self.t = 0.0

    def set(self, sets, parameters):
        for name, value in sets.items():
            v = self.vars[name]
            if (v.causality == "parameter") != parameters:
                continue
            vr = [v.valueReference]
            if v.type == "Real":
                self.fmu.setReal(vr, [float(value)])
            elif v.type == "Float64":
                self.fmu.setFloat64(vr, [float(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            elif v.type == "Integer":
                self.fmu.setInteger(vr, [int(value)])
            elif v.type == "Int32":
                self.fmu.setInt32(vr, [int(value)])
            else:
                self.fmu.setString(vr, [str(value)])

    def run(self, steps, h):
        rec = []
        vrs = [v.valueReference for v in self.outputs]
        for _ in range(steps):
            self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
            self.t += h
            rec.append(self.fmu.getFloat64(vrs) if self.fmi3 else self.fmu.getReal(vrs))
        return np.array(rec)

    def get_state(self):
        return self.fmu.getFMUState() if self.fmi3 else self.fmu.getFMUstate()

    def set_state(self, state):
        return self.fmu.setFMUState(state) if self.fmi3 else self.fmu.setFMUstate(state)

    def free_state(self, state):
        return self.fmu.freeFMUState(state) if self.fmi3 else self.fmu.freeFMUstate(state)

    def serialize(self, state):
        return self.fmu.serializeFMUState(state) if self.fmi3 else self.fmu.serializeFMUstate(state)

    def deserialize(self, blob):
        return self.fmu.deserializeFMUState(blob) if self.fmi3 else self.fmu.deSerializeFMUstate(blob)


def same_bits(a, b):
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def cmd_roundtrip(args):
    md = read_model_description(args.fmu)
    unzipdir = extract(args.fmu)
    sets = parse_assignments(args.set)
    ok = True

    a = Driver(md, unzipdir, "a", sets)
    a.run(args.steps, args.step)
    t_saved = a.t
    state = a.get_state()
    first = a.run(args.steps, args.step)
    a.set_state(state)
    a.t = t_saved
    again = a.run(args.steps, args.step)
    if not same_bits(first, again):
        print("get/set FMU state: continuation differs, max diff", np.max(np.abs(first - again)))
        ok = False
    if md.coSimulation.canSerializeFMUstate:
        blob = a.serialize(state)
        restored = a.deserialize(blob)
        a.set_state(restored)
        a.t = t_saved
        third = a.run(args.steps, args.step)
        if not same_bits(first, third):
            print("serialize/deserialize: continuation differs")
            ok = False
        a.free_state(restored)
        if ok:
            print("SERIALIZE IDENTICAL")
    else:
        # Said, never skipped in silence: a caller that needs the serialized
        # round trip looks for SERIALIZE IDENTICAL.
        print("SERIALIZE NOT TESTED: the FMU does not declare canSerializeFMUstate")
    a.free_state(state)
    if ok:
        print("ROUNDTRIP IDENTICAL over", args.steps, "steps")

    # Two instances: b gets perturbed inputs and is stepped interleaved with c;
    # c must reproduce a fresh run of the same inputs alone.
    alone = Driver(md, unzipdir, "alone", sets).run(2 * args.steps, args.step)
    causality = {x.name: x.causality for x in md.modelVariables}
    perturbed = {k: (v * 1.1 + 1e-3 if causality[k] == "input" and isinstance(v, float) else v) for k, v in sets.items()}
    b = Driver(md, unzipdir, "b", perturbed)
    c = Driver(md, unzipdir, "c", sets)
    rec = []
    for _ in range(2 * args.steps):
        b.run(1, args.step)
        rec.append(c.run(1, args.step)[0])
    if same_bits(np.array(rec), alone):
        print("INSTANCES INDEPENDENT")
    else:
        print("instances interfere: c differs from the run alone")
        ok = False
    for d in (a, b, c):
        d.fmu.terminate()
        d.fmu.freeInstance()
    return 0 if ok else 1


def simulate_with_signals(fmu, md, sets, step, steps):
    """fmpy.simulate_fmu with the Real inputs of `sets` as sinusoidal signals and the rest as start values."""
    variables = {v.name: v for v in md.modelVariables}
    signals = {k: v for k, v in sets.items() if variables[k].causality == "input" and variables[k].type in ("Real", "Float64")}
    starts = {k: v for k, v in sets.items() if k not in signals}
    stop = steps * step
    inputs = None
    if signals:
        t = np.linspace(0.0, stop, 4 * steps + 1)
        inputs = np.array(
            [tuple([tk] + [v * (1.0 + 0.2 * np.sin(2.0 * np.pi * tk / stop)) for v in signals.values()]) for tk in t],
            dtype=[("time", np.float64)] + [(k, np.float64) for k in signals],
        )
    return fmpy.simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=stop, output_interval=step, input=inputs, start_values=starts)


def cmd_compare(args):
    sets = parse_assignments(args.set)
    ra = simulate_with_signals(args.fmu_a, read_model_description(args.fmu_a), sets, args.step, args.steps)
    rb = simulate_with_signals(args.fmu_b, read_model_description(args.fmu_b), sets, args.step, args.steps)
    if ra.dtype.names != rb.dtype.names or len(ra) != len(rb):
        print("different recordings:", ra.dtype.names, len(ra), "against", rb.dtype.names, len(rb))
        return 1
    ok = True
    for name in ra.dtype.names:
        a, b = ra[name], rb[name]
        if a.dtype.kind == "f":
            same = np.array_equal(a.astype(np.float64).view(np.uint64), b.astype(np.float64).view(np.uint64))
        else:
            same = list(a) == list(b)
        if not same:
            print("column", name, "differs; first values", a[:3], b[:3])
            ok = False
    if not ok:
        return 1
    print("IDENTICAL", len(ra), "rows", len(ra.dtype.names), "columns:", ",".join(ra.dtype.names))
    # Directional derivatives, where FMU_A (read as FMI 2.0 or 3.0) declares them: the
    # Jacobian of the Real outputs (or those of --jacobian) by the Real inputs after N
    # steps, column by column.
    md_a, md_b = read_model_description(args.fmu_a), read_model_description(args.fmu_b)
    if md_a.coSimulation.providesDirectionalDerivative:
        jac = []
        for md, fmu in ((md_a, args.fmu_a), (md_b, args.fmu_b)):
            d = Driver(md, extract(fmu), "jacobian", sets)
            d.run(args.steps, args.step)
            outs = [v.valueReference for v in d.outputs if not args.jacobian or v.name in args.jacobian.split(",")]
            ins = [v.valueReference for v in md.modelVariables if v.causality == "input" and v.type in ("Real", "Float64")]
            cols = [d.fmu.getDirectionalDerivative(outs, [k], [1.0]) for k in ins]
            jac.append(np.array(cols, dtype=np.float64))
            d.fmu.terminate()
            d.fmu.freeInstance()
        if jac[0].shape != jac[1].shape or not same_bits(jac[0], jac[1]):
            print("directional derivatives differ:", jac[0], jac[1])
            return 1
        print("DIRECTIONAL DERIVATIVES IDENTICAL", jac[0].shape, "nonzero", int(np.count_nonzero(jac[0])))
    return 0


def cmd_ssp_validate(args):
    """Validate an SSP archive against the SSP 1.0 schemas in args.schemas (lxml),
    then read it with fmpy's SSP reader (which validates with its own copy)."""
    import zipfile
    from lxml import etree
    from fmpy.ssp.ssd import read_ssd
    z = zipfile.ZipFile(args.ssp)
    for name in z.namelist():
        xsd = {".ssd": "SystemStructureDescription.xsd", ".ssv": "SystemStructureParameterValues.xsd"}.get(os.path.splitext(name)[1])
        if xsd:
            schema = etree.XMLSchema(file=os.path.join(args.schemas, xsd))
            if not schema.validate(etree.fromstring(z.read(name))):
                print("INVALID", name, [str(e) for e in schema.error_log])
                return 1
    ssd = read_ssd(args.ssp, validate=True)
    for c in ssd.system.elements:
        values = [(p.name, p.value) for b in c.parameterBindings for ps in b.parameterValues for p in ps.parameters]
        print("component", c.name, c.source, values)
    print("connections", len(ssd.system.connections))
    print("VALID")
    return 0


def cmd_libcosim_ssp(args):
    """Run an SSP archive in libcosim (libcosimpy) at a fixed step; write `time`
    and the recorded `instance.variable` columns (Real) at every step."""
    from libcosimpy.CosimExecution import CosimExecution
    ex = CosimExecution.from_ssp_file(ssp_path=args.ssp, step_size=int(round(args.step * 1e9)))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    cols = []
    for rec in args.record:
        inst, var = rec.split(".", 1)
        vr = [v.reference for v in ex.slave_variables(index[inst]) if v.name.decode() == var][0]
        cols.append((index[inst], vr))
    from libcosimpy.CosimObserver import CosimObserver
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    rows = []
    for k in range(args.steps + 1):
        if k > 0:
            ex.step()
        row = [k * args.step]
        for (si, vr) in cols:
            row.append(obs.last_real_values(slave_index=si, variable_references=[vr])[0])
        rows.append(row)
    with open(args.out, "w") as f:
        f.write(",".join(["time"] + args.record) + "\n")
        for r in rows:
            f.write(",".join(repr(float(x)) for x in r) + "\n")
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    v = sub.add_parser("validate")
    v.add_argument("fmu")
    s = sub.add_parser("simulate")
    s.add_argument("fmu")
    s.add_argument("--stop", type=float, required=True)
    s.add_argument("--step", type=float, required=True)
    s.add_argument("--out", required=True)
    s.add_argument("--input")
    s.add_argument("--output")
    s.add_argument("--start", action="append")
    s.add_argument("--me", action="store_true")
    s.add_argument("--rtol", type=float, default=1e-6)
    s.add_argument("--count-calls", action="store_true")
    s.add_argument("--max-steps", type=int)
    s.add_argument("--event-mode", action="store_true")
    s.add_argument("--early-return", action="store_true")
    r = sub.add_parser("roundtrip")
    r.add_argument("fmu")
    r.add_argument("--step", type=float, required=True)
    r.add_argument("--steps", type=int, default=20)
    r.add_argument("--set", action="append")
    c = sub.add_parser("compare")
    c.add_argument("fmu_a")
    c.add_argument("fmu_b")
    c.add_argument("--step", type=float, required=True)
    c.add_argument("--steps", type=int, required=True)
    c.add_argument("--set", action="append")
    c.add_argument("--jacobian", help="the outputs to differentiate, comma-separated (default: every Real output)")
    sv = sub.add_parser("ssp-validate")
    sv.add_argument("ssp")
    sv.add_argument("--schemas", required=True)
    lc = sub.add_parser("libcosim-ssp")
    lc.add_argument("ssp")
    lc.add_argument("--step", type=float, required=True)
    lc.add_argument("--steps", type=int, required=True)
    lc.add_argument("--out", required=True)
    lc.add_argument("--record", action="append", required=True)
    args = p.parse_args()
    return {"validate": cmd_validate, "simulate": cmd_simulate, "roundtrip": cmd_roundtrip, "compare": cmd_compare, "ssp-validate": cmd_ssp_validate, "libcosim-ssp": cmd_libcosim_ssp}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())

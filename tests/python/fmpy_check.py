"""FMPy checks of torsion's exported FMUs, all in one Python process.

Driven by tests/fmi_interop.rs:  python fmpy_check.py JOB.json RESULT.json

JOB.json:
  {"fmus": [{"name": ..., "path": ".../X.fmu", "h": 0.001, "steps": 200,
             "times": [t_0 .. t_steps], "inputs": {"u": [u(t_0) ..]},
             "outputs": ["y", ...], "split": 100}, ...]}

For every FMU, RESULT.json gets
  problems   fmpy.validation.validate_fmu (what `fmpy validate` prints), a list
  sim        fmpy.simulate_fmu with the input signal: {"time": [...], "y": [...]}
  serialize  instance a runs all steps (doStep(t_k, h), constant h) and
             serializes its state at step `split`; a second instance b of the same
             FMU deserializes it and continues: b's outputs must equal a's from
             `split` on (bit for bit), and so must a's own roll-back with
             fmi2SetFMUstate
  serialize_grid  the same with the steps of simulate_fmu, t_{k+1} - t_k
  illegal    a list of illegal calls with the status they returned and the
             logged message
Errors are reported, not raised, so one bad FMU does not hide the others.
"""

import ctypes
import json
import math
import sys
import traceback

import numpy as np
import fmpy
import atexit
import shutil

from fmpy import calloc, extract, free, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2FMUstate,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu


def extract_for_this_process(path):
    """fmpy.extract into a fresh temporary folder that is removed when this process exits (FMPy
    leaves the folder to the caller; one unpacked FMU is ~32 MB)."""
    d = extract(path)
    atexit.register(shutil.rmtree, d, True)
    return d

MESSAGES = []


def _logger(env, instance, status, category, message):
    MESSAGES.append((status, (message or b"").decode("utf-8", "replace")))


CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = fmi2CallbackLoggerTYPE(_logger)
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(ctypes.byref(CALLBACKS))


class Unit:
    """One extracted FMU with its variable table."""

    def __init__(self, job):
        self.job = job
        self.md = read_model_description(job["path"])
        self.dir = extract_for_this_process(job["path"])
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.inputs = job["inputs"]
        self.outputs = job["outputs"]

    def slave(self, name):
        s = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        s.instantiate(callbacks=CALLBACKS)
        return s

    def set_inputs(self, s, k):
        if self.inputs:
            vrs = [self.vars[n].valueReference for n in self.inputs]
            s.setReal(vrs, [self.inputs[n][k] for n in self.inputs])

    def read(self, s):
        out = []
        for n in self.outputs:
            v = self.vars[n]
            if v.type == "Real":
                out.append(s.getReal([v.valueReference])[0])
            elif v.type == "Integer":
                out.append(float(s.getInteger([v.valueReference])[0]))
            else:
                out.append(1.0 if s.getBoolean([v.valueReference])[0] else 0.0)
        return out

    def start(self, s, with_inputs=True):
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        if with_inputs:
            self.set_inputs(s, 0)
        s.exitInitializationMode()


def simulate(u):
    job = u.job
    signal = None
    if u.inputs:
        dtype = [("time", np.float64)] + [(n, np.float64) for n in u.inputs]
        signal = np.zeros(len(job["times"]), dtype=dtype)
        signal["time"] = job["times"]
        for n, values in u.inputs.items():
            signal[n] = values
    res = simulate_fmu(
        u.dir,  # the already extracted FMU (saves unzipping the binary again)
        start_time=0.0,
        stop_time=job["times"][-1],
        output_interval=job["h"],
        input=signal,
        output=u.outputs,
        validate=True,
    )
    out = {"time": [float(t) for t in res["time"]]}
    for n in u.outputs:
        out[n] = [float(x) for x in res[n]]
    return out


def serialize(u, constant_step):
    """constant_step: doStep(t_k, h) with the nominal h (as libcosim); else
    doStep(t_k, t_{k+1} - t_k) as simulate_fmu (steps that differ from h in the last bits)."""
    job = u.job
    h, steps, split = job["h"], job["steps"], job["split"]
    times = job["times"]

    def step(s, k):
        s.doStep(times[k], h if constant_step else times[k + 1] - times[k])
    a = u.slave("a")
    u.start(a)
    ya, blob, state = [], None, None
    for k in range(steps):
        if k == split:
            state = a.getFMUstate()
            blob = a.serializeFMUstate(state)
        u.set_inputs(a, k)
        step(a, k)
        ya.append(u.read(a))
    # A second instance of the same FMU (same library, one process) continues from the bytes.
    b = u.slave("b")
    u.start(b, with_inputs=False)
    sb = b.deSerializeFMUstate(blob)
    b.setFMUstate(sb)
    b.freeFMUstate(sb)
    yb = []
    for k in range(split, steps):
        u.set_inputs(b, k)
        step(b, k)
        yb.append(u.read(b))
    # Roll-back of a with the in-memory state.
    a.setFMUstate(state)
    a.freeFMUstate(state)
    yr = []
    for k in range(split, steps):
        u.set_inputs(a, k)
        step(a, k)
        yr.append(u.read(a))
    a.terminate()
    b.terminate()
    b.fmi2FreeInstance(b.component)  # keep the library loaded for a
    a.freeInstance()
    return {
        "bytes": len(blob),
        "steps_compared": len(yb),
        "deserialized_equal": ya[split:] == yb,
        "rollback_equal": ya[split:] == yr,
        "max_abs_diff": max([abs(p - q) for ra, rb in zip(ya[split:], yb) for p, q in zip(ra, rb)] + [0.0]),
    }


def attempt(case, fn, expect_status=3):
    """Run fn (an FMI call); record its status and the messages it logged."""
    n0 = len(MESSAGES)
    try:
        fn()
        status = 0
    except FMICallException as e:
        status = e.status
    except Exception as e:  # e.g. "Failed to instantiate model"
        status = "exception: %s" % e
    return {
        "case": case,
        "status": status,
        "expected": expect_status,
        "messages": [m for _, m in MESSAGES[n0:]],
    }


def illegal(u):
    job = u.job
    h = job["h"]
    s = u.slave("illegal")
    c = s.component
    real_in = [v for v in u.md.modelVariables if v.causality == "input" and v.type == "Real"]
    settable = real_in or [
        v for v in u.md.modelVariables if v.causality == "parameter" and v.type == "Real"
    ]
    n_vars = len(u.md.modelVariables)
    out = []
    out.append(attempt("DoStep before initialization", lambda: s.doStep(0.0, h)))
    out.append(attempt("Reset from the Error state", s.reset, 0))
    out.append(attempt("Terminate before initialization", s.terminate))
    s.reset()
    out.append(attempt("ExitInitializationMode before Enter", s.exitInitializationMode))
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    out.append(attempt("GetReal of an unknown value reference", lambda: s.getReal([n_vars + 7])))
    s.reset()
    if settable:
        vr = settable[0].valueReference
        out.append(attempt("SetReal NaN", lambda: s.setReal([vr], [math.nan])))
        s.reset()
        out.append(attempt("SetReal +inf", lambda: s.setReal([vr], [math.inf])))
        s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    out.append(
        attempt("GetReal with null pointers", lambda: s.fmi2GetReal(c, None, 1, None))
    )
    s.reset()
    out.append(
        attempt(
            "DoStep on a pointer that is not an instance",
            lambda: s.fmi2DoStep(ctypes.c_void_p(0x1000), 0.0, h, 1),
        )
    )
    out.append(
        attempt("DeSerializeFMUstate of garbage", lambda: s.deSerializeFMUstate(b"garbage bytes"))
    )
    s.reset()
    u.start(s)
    out.append(attempt("DoStep at a wrong communication point", lambda: s.doStep(5.0, h)))
    s.reset()
    u.start(s)
    out.append(attempt("DoStep with h = 0", lambda: s.doStep(0.0, 0.0)))
    s.reset()
    u.start(s)
    out.append(
        attempt(
            "GetDirectionalDerivative (not provided)",
            lambda: s.getDirectionalDerivative([0], [0], [1.0]),
        )
    )
    s.reset()

    def normal_run():
        u.start(s)
        for k in range(3):
            u.set_inputs(s, k)
            s.doStep(job["times"][k], job["times"][k + 1] - job["times"][k])
        s.terminate()

    out.append(attempt("a normal run after all the errors", normal_run, 0))
    s.freeInstance()

    def wrong_guid():
        w = FMU2Slave(
            guid="{00000000-0000-0000-0000-000000000000}",
            unzipDirectory=u.dir,
            modelIdentifier=u.md.coSimulation.modelIdentifier,
            instanceName="wrong_guid",
        )
        try:
            w.instantiate(callbacks=CALLBACKS)
        finally:
            w.freeLibrary()

    r = attempt("Instantiate with a wrong GUID", wrong_guid, "exception: Failed to instantiate model")
    out.append(r)
    return out


def main():
    job_path, out_path = sys.argv[1], sys.argv[2]
    with open(job_path) as f:
        job = json.load(f)
    results = {"fmpy": fmpy.__version__, "numpy": np.__version__, "fmus": []}
    for fj in job["fmus"]:
        r = {"name": fj["name"]}
        try:
            r["problems"] = [str(p) for p in validate_fmu(fj["path"])]
            u = Unit(fj)
            r["sim"] = simulate(u)
            r["serialize"] = serialize(u, constant_step=True)
            r["serialize_grid"] = serialize(u, constant_step=False)
            r["illegal"] = illegal(u)
        except Exception:
            r["exception"] = traceback.format_exc()
        results["fmus"].append(r)
    with open(out_path, "w") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main()

"""FMPy checks of torsion's FMI 3.0 FMUs (and their FMI 2.0 twins), in one Python process.

Driven by tests/fmi3_interop.rs:  python fmpy3_check.py JOB.json RESULT.json

JOB.json:
  {"fmus": [{"name": ..., "path3": ".../X3.fmu", "path2": ".../X2.fmu", "h": 0.001,
             "steps": 200, "split": 100, "times": [t_0 .. t_steps],
             "inputs": {"u": [u(t_0) ..]},
             "outputs3": [[name, valueReference, type, nElements], ...],
             "outputs2": [name, ...]}, ...]}

For every FMU, RESULT.json gets
  problems   fmpy.validation.validate_fmu of the FMI 3.0 FMU (what `fmpy validate` prints)
  sim3       fmpy.simulate_fmu of the FMI 3.0 FMU with the input signal:
             {"time": [...], name: [row, ...]} (a row is a list of the array's elements)
  sim2       the same for the FMI 2.0 FMU: {"time": [...], name: [value, ...]}
  serialize  instance a runs all steps (doStep(t_k, h), constant h) and serializes
             its state at step `split`; instance b deserializes it and continues;
             b's outputs must equal a's from `split` on, bit for bit, and so must
             a's own roll-back with fmi3SetFMUState
  illegal    illegal calls with the status they returned and the logged message
Errors are reported, not raised, so one bad FMU does not hide the others.
"""

import ctypes
import json
import math
import sys
import traceback
from types import SimpleNamespace

import numpy as np
import fmpy
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

import fmpy_check  # the FMI 2.0 checks: attempt(), the message list, simulate() of scalar outputs
from fmpy_check import MESSAGES, attempt, extract_for_this_process


def _log(env, status, category, message):
    MESSAGES.append((status, (message or b"").decode("utf-8", "replace")))


class Unit:
    def __init__(self, job):
        self.job = job
        self.md = read_model_description(job["path3"])
        self.dir = extract_for_this_process(job["path3"])
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.inputs = job["inputs"]
        self.outputs = job["outputs3"]

    def slave(self, name, token=None):
        s = FMU3Slave(
            guid=token or self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        s.instantiate(logMessage=_log)
        return s

    def set_inputs(self, s, k):
        if self.inputs:
            vrs = [self.vars[n].valueReference for n in self.inputs]
            s.setFloat64(vrs, [self.inputs[n][k] for n in self.inputs])

    def read(self, s):
        out = []
        for name, vr, ty, n in self.outputs:
            if ty == "Real":
                out.append(s.getFloat64([vr], n))
            elif ty == "Integer":
                out.append([float(x) for x in s.getInt32([vr], n)])
            else:
                out.append([1.0 if x else 0.0 for x in s.getBoolean([vr], n)])
        return out

    def start(self, s, with_inputs=True):
        s.enterInitializationMode(startTime=0.0)
        if with_inputs:
            self.set_inputs(s, 0)
        s.exitInitializationMode()


def simulate_arrays(job, path, outputs):
    """simulate_fmu with the job's input signal; a row of an array output is the list of its elements."""
    signal = None
    if job["inputs"]:
        dtype = [("time", np.float64)] + [(n, np.float64) for n in job["inputs"]]
        signal = np.zeros(len(job["times"]), dtype=dtype)
        signal["time"] = job["times"]
        for n, values in job["inputs"].items():
            signal[n] = values
    res = simulate_fmu(
        path,
        start_time=0.0,
        stop_time=job["times"][-1],
        output_interval=job["h"],
        input=signal,
        output=outputs,
        validate=True,
    )
    out = {"time": [float(t) for t in res["time"]]}
    for n in outputs:
        out[n] = np.asarray(res[n], dtype=np.float64).tolist()
    return out


def serialize(u):
    job = u.job
    h, steps, split, times = job["h"], job["steps"], job["split"], job["times"]
    a = u.slave("a")
    u.start(a)
    ya, blob, state = [], None, None
    for k in range(steps):
        if k == split:
            state = a.getFMUState()
            blob = a.serializeFMUState(state)
        u.set_inputs(a, k)
        a.doStep(times[k], h)
        ya.append(u.read(a))
    b = u.slave("b")
    u.start(b, with_inputs=False)
    sb = b.deserializeFMUState(blob)
    b.setFMUState(sb)
    b.freeFMUState(sb)
    yb = []
    for k in range(split, steps):
        u.set_inputs(b, k)
        b.doStep(times[k], h)
        yb.append(u.read(b))
    a.setFMUState(state)
    a.freeFMUState(state)
    yr = []
    for k in range(split, steps):
        u.set_inputs(a, k)
        a.doStep(times[k], h)
        yr.append(u.read(a))
    a.terminate()
    b.terminate()
    b.fmi3FreeInstance(b.component)  # keep the library loaded for a
    a.freeInstance()
    return {
        "bytes": len(blob),
        "steps_compared": len(yb),
        "deserialized_equal": ya[split:] == yb,
        "rollback_equal": ya[split:] == yr,
    }


def illegal(u):
    job = u.job
    h = job["h"]
    s = u.slave("illegal")
    c = s.component
    settable = [v for v in u.md.modelVariables if v.causality == "input" and v.type == "Float64"] or [
        v for v in u.md.modelVariables if v.causality == "parameter" and v.type == "Float64" and not v.dimensions
    ]
    n_vars = max(v.valueReference for v in u.md.modelVariables) + 1
    out = []
    out.append(attempt("DoStep before initialization", lambda: s.doStep(0.0, h)))
    out.append(attempt("Reset from the Error state", s.reset, 0))
    out.append(attempt("Terminate before initialization", s.terminate))
    s.reset()
    out.append(attempt("ExitInitializationMode before Enter", s.exitInitializationMode))
    s.reset()
    s.enterInitializationMode(startTime=0.0)
    out.append(attempt("GetFloat64 of an unknown value reference", lambda: s.getFloat64([n_vars + 7])))
    s.reset()
    if settable:
        vr = settable[0].valueReference
        out.append(attempt("SetFloat64 NaN", lambda: s.setFloat64([vr], [math.nan])))
        s.reset()
        out.append(attempt("SetFloat64 +inf", lambda: s.setFloat64([vr], [math.inf])))
        s.reset()
    s.enterInitializationMode(startTime=0.0)
    out.append(attempt("GetFloat64 with null pointers", lambda: s.fmi3GetFloat64(c, None, 1, None, 1)))
    s.reset()
    out.append(
        attempt(
            "DoStep on a pointer that is not an instance",
            lambda: s.fmi3DoStep(ctypes.c_void_p(0x1000), 0.0, h, True, None, None, None, None),
        )
    )
    out.append(attempt("DeserializeFMUState of garbage", lambda: s.deserializeFMUState(b"garbage bytes")))
    s.reset()
    u.start(s)
    out.append(attempt("DoStep at a wrong communication point", lambda: s.doStep(5.0, h)))
    s.reset()
    u.start(s)
    out.append(attempt("DoStep with h = 0", lambda: s.doStep(0.0, 0.0)))
    s.reset()
    u.start(s)
    out.append(attempt("DoStep with h = NaN", lambda: s.doStep(0.0, math.nan)))
    s.reset()
    u.start(s)
    out.append(attempt("EnterEventMode (no Event Mode)", s.enterEventMode))
    s.reset()
    u.start(s)
    out.append(attempt("GetDirectionalDerivative (not provided)", lambda: s.getDirectionalDerivative([0], [0], [1.0])))
    s.reset()

    def normal_run():
        u.start(s)
        for k in range(3):
            u.set_inputs(s, k)
            s.doStep(job["times"][k], job["times"][k + 1] - job["times"][k])
        s.terminate()

    out.append(attempt("a normal run after all the errors", normal_run, 0))
    s.freeInstance()

    def wrong_token():
        w = FMU3Slave(
            guid="{00000000-0000-0000-0000-000000000000}",
            unzipDirectory=u.dir,
            modelIdentifier=u.md.coSimulation.modelIdentifier,
            instanceName="wrong_token",
        )
        try:
            w.instantiate(logMessage=_log)
        finally:
            w.freeLibrary()

    out.append(attempt("Instantiate with a wrong instantiationToken", wrong_token, "exception: Failed to instantiate FMU"))
    return out


def main():
    job_path, out_path = sys.argv[1], sys.argv[2]
    with open(job_path) as f:
        job = json.load(f)
    results = {"fmpy": fmpy.__version__, "numpy": np.__version__, "fmus": []}
    for fj in job["fmus"]:
        r = {"name": fj["name"]}
        try:
            r["problems"] = [str(p) for p in validate_fmu(fj["path3"])]
            u = Unit(fj)
            r["sim3"] = simulate_arrays(fj, u.dir, [o[0] for o in fj["outputs3"]])
            fmi2 = SimpleNamespace(job=fj, inputs=fj["inputs"], dir=fj["path2"], outputs=fj["outputs2"])
            r["sim2"] = fmpy_check.simulate(fmi2)
            r["serialize"] = serialize(u)
            r["illegal"] = illegal(u)
        except Exception:
            r["exception"] = traceback.format_exc()
        results["fmus"].append(r)
    with open(out_path, "w") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main()

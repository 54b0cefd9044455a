"""FMPy runs the foreign FMI 3.0 FMUs and the SSP of tests/fmi3_foreign.rs.

    python fmpy3_foreign.py JOB.json RESULT.json

JOB.json: {"runs": [RUN, ...], "ssps": [SSP, ...]}

RUN: {"tag": t, "fmu": path, "set": [[name, value], ...], "get": [name, ...]} — instantiate,
set the values (before initialization, as torsion does), enter / exit initialization at t = 0,
get the values. Names are scalars or array elements `x[i]` / `A[i,j]` (1-based, row-major, as
torsion names them); an element is set by setting its whole array (the start values, with the
elements given). Integers travel as Python ints (exact). Result: {t: {name: value}}.

SSP: {"tag": t, "ssp": path, "steps": N, "h": h} — FMPy's SSP simulation covers FMI 2.0 only
(fmpy.ssp.simulation uses FMU2Slave), so here FMPy reads and validates the SSD against the SSP
1.0 schemas (fmpy.ssp.ssd.read_ssd), and this script runs its FMI 3.0 components with FMPy's
FMU3Slave the way libcosim's fixed-step master does (Jacobi): instantiate every component,
apply its inline parameter bindings, initialize, copy the outputs at t0 to the connected inputs
(as the masters' initialization does); then at t_k = k·h, k = 0 … N: read and record
every output connector (a feedthrough output from the inputs of the previous transfer), copy
every connection's start connector value to its end connector, and (k < N) step every
component from t_k by h. Result: {t: {"comp.connector": [x_0 … x_N]}}.
"""

import atexit
import json
import re
import shutil
import sys
import tempfile
import zipfile

import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy.ssp.ssd import read_ssd

GETTERS = {
    "Float64": "Float64", "Float32": "Float32", "Int8": "Int8", "UInt8": "UInt8", "Int16": "Int16",
    "UInt16": "UInt16", "Int32": "Int32", "UInt32": "UInt32", "Int64": "Int64", "UInt64": "UInt64",
    "Boolean": "Boolean",
}


def extract_for_this_process(path):
    d = extract(path)
    atexit.register(shutil.rmtree, d, True)
    return d


class Unit:
    """One FMU3Slave with element addressing."""

    def __init__(self, path, name):
        self.md = read_model_description(path)
        self.var = {v.name: v for v in self.md.modelVariables}
        self.by_vr = {v.valueReference: v for v in self.md.modelVariables}
        unzip = extract_for_this_process(path)
        self.s = FMU3Slave(guid=self.md.guid, unzipDirectory=unzip,
                           modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.s.instantiate()
        self.arrays = {}  # array name -> list of values to set (starts, then the given elements)

    def extents(self, v):
        out = []
        for d in v.dimensions:
            if d.start is not None:
                out.append(int(d.start))
            else:
                out.append(int(self.by_vr[d.valueReference].start))
        return out

    def resolve(self, name):
        """(variable, flat element index or None, number of elements)."""
        m = re.fullmatch(r"(.*)\[([0-9, ]+)\]", name)
        if m and m.group(1) in self.var and self.var[m.group(1)].dimensions:
            v = self.var[m.group(1)]
            ext = self.extents(v)
            idx = [int(k) - 1 for k in m.group(2).split(",")]
            flat = 0
            for e, k in zip(ext, idx):
                flat = flat * e + k
            n = 1
            for e in ext:
                n *= e
            return v, flat, n
        return self.var[name], None, 1

    def convert(self, v, x):
        if v.type in ("Float64", "Float32"):
            return float(x)
        if v.type == "Boolean":
            return bool(x) if not isinstance(x, str) else x == "true"
        return int(x)

    def starts(self, v, n):
        s = v.start
        if s is None:
            return [self.convert(v, 0)] * n
        parts = str(s).split() if not isinstance(s, (list, tuple)) else list(s)
        vals = [self.convert(v, p) for p in parts]
        return vals * n if len(vals) == 1 else vals

    def set(self, name, x):
        v, k, n = self.resolve(name)
        setter = getattr(self.s, "set" + GETTERS[v.type])
        if k is None:
            setter([v.valueReference], [self.convert(v, x)])
        else:
            vals = self.arrays.setdefault(v.name, self.starts(v, n))
            vals[k] = self.convert(v, x)
            setter([v.valueReference], list(vals))

    def get(self, name):
        v, k, n = self.resolve(name)
        getter = getattr(self.s, "get" + GETTERS[v.type])
        vals = list(getter([v.valueReference], nValues=n))
        x = vals[0 if k is None else k]
        return bool(x) if v.type == "Boolean" else x

    def init(self):
        self.s.enterInitializationMode(startTime=0.0)
        self.s.exitInitializationMode()

    def free(self):
        self.s.terminate()
        self.s.freeInstance()


def number(x):
    if isinstance(x, bool):
        return 1 if x else 0
    if isinstance(x, int):
        return str(x)  # exact, whatever its size
    return float(x)


def run(job):
    u = Unit(job["fmu"], job["tag"])
    for name, x in job["set"]:
        u.set(name, x)
    u.init()
    out = {n: number(u.get(n)) for n in job["get"]}
    u.free()
    return out


def ssp(job):
    ssd = read_ssd(job["ssp"], validate=True)
    tmp = tempfile.mkdtemp(prefix="fmpy3_foreign_")
    atexit.register(shutil.rmtree, tmp, True)
    units, outputs = {}, []
    with zipfile.ZipFile(job["ssp"]) as z:
        for c in ssd.system.elements:
            path = z.extract(c.source, tmp)
            u = Unit(path, c.name)
            for b in c.parameterBindings:
                for ps in b.parameterValues:
                    for p in ps.parameters:
                        u.set(p.name, p.value)
            u.init()
            units[c.name] = u
            outputs += [(c.name, k.name) for k in c.connectors if k.kind == "output"]
    series = {"%s.%s" % o: [] for o in outputs}
    h = job["h"]
    # initialization: the outputs at t0 reach the connected inputs before the first point
    now = {o: units[o[0]].get(o[1]) for o in outputs}
    for con in ssd.system.connections:
        units[con.endElement].set(con.endConnector, now[(con.startElement, con.startConnector)])
    for k in range(job["steps"] + 1):
        now = {o: units[o[0]].get(o[1]) for o in outputs}
        for c, n in outputs:
            series["%s.%s" % (c, n)].append(number(now[(c, n)]))
        for con in ssd.system.connections:
            units[con.endElement].set(con.endConnector, now[(con.startElement, con.startConnector)])
        if k < job["steps"]:
            for u in units.values():
                u.s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    for u in units.values():
        u.free()
    return series


def main(job_path, out_path):
    job = json.load(open(job_path))
    res = {"fmpy": fmpy.__version__, "runs": {}, "ssps": {}}
    for r in job.get("runs", []):
        res["runs"][r["tag"]] = run(r)
    for s in job.get("ssps", []):
        res["ssps"][s["tag"]] = ssp(s)
    json.dump(res, open(out_path, "w"))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])

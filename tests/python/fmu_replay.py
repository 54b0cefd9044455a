"""FMPy steps an FMU with a recorded input sequence (tests/fmu_import.rs).

    python fmu_replay.py JOB.json RESULT.json

JOB.json: {"fmu": path, "h": step, "steps": N, "params": {name: value},
           "input": name, "u": [u_0 .. u_{N-1}],
           "state_outputs": [names], "ft_outputs": [names]}

Calling sequence (the one torsion's importer uses): instantiate, (FMI 2:
setupExperiment(t0 = 0)), set the parameters, enter / exit initialization; then
for k = 0 .. N-1: set input = u_k, read the feedthrough outputs, doStep(k*h, h),
read the state-only outputs. RESULT.json: {"state": {name: [y_0 .. y_N]}, "ft":
{name: [y_0 .. y_{N-1}]}, "fmpy": version}; y_0 of a state output is the value
after initialization.
"""

import json
import sys

import fmpy
import atexit
import shutil

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave


def extract_for_this_process(path):
    """fmpy.extract into a fresh temporary folder that is removed when this process exits (FMPy
    leaves the folder to the caller; one unpacked FMU is ~32 MB)."""
    d = extract(path)
    atexit.register(shutil.rmtree, d, True)
    return d


def main(job_path, out_path):
    job = json.load(open(job_path))
    md = read_model_description(job["fmu"])
    unzip = extract_for_this_process(job["fmu"])
    var = {v.name: v for v in md.modelVariables}
    v3 = md.fmiVersion.startswith("3")
    cls = FMU3Slave if v3 else FMU2Slave
    s = cls(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="replay", requireFunctions=False)
    s.instantiate()

    def setv(name, x):
        v = var[name]
        if v.type in ("Real", "Float64"):
            (s.setFloat64 if v3 else s.setReal)([v.valueReference], [float(x)])
        elif v.type == "Boolean":
            s.setBoolean([v.valueReference], [bool(x)])
        else:
            (s.setInt32 if v3 else s.setInteger)([v.valueReference], [int(x)])

    def getr(names):
        vrs = [var[n].valueReference for n in names]
        return list((s.getFloat64 if v3 else s.getReal)(vrs)) if vrs else []

    if not v3:
        s.setupExperiment(startTime=0.0)
    for name, x in job["params"].items():
        setv(name, x)
    if v3:
        s.enterInitializationMode(startTime=0.0)
    else:
        s.enterInitializationMode()
    s.exitInitializationMode()
    so, fo = job["state_outputs"], job["ft_outputs"]
    state = {n: [x] for n, x in zip(so, getr(so))}
    ft = {n: [] for n in fo}
    h = job["h"]
    for k in range(job["steps"]):
        setv(job["input"], job["u"][k])
        for n, x in zip(fo, getr(fo)):
            ft[n].append(x)
        s.doStep(currentCommunicationPoint=0.0 + k * h, communicationStepSize=h)
        for n, x in zip(so, getr(so)):
            state[n].append(x)
    s.terminate()
    s.freeInstance()
    json.dump({"state": state, "ft": ft, "fmpy": fmpy.__version__}, open(out_path, "w"))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])

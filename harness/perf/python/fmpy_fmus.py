"""FMPy row (4c) of compare: the exported FMUs of the IP experiment's instances (p["instances"],
[name, kind] pairs of the description: ref Step, ctrl IP, enc Encoder, plant TwoMass) stepped by
FMPy's FMU2Slave from a Python master loop with the Gauss-Seidel order of torsion's master
(doStep of all at t_k, then the communication point at t_k+1: the description's connections in
the master's order, p["connections"]: plant.phi_m -> enc.phi, ref.y -> ctrl.r, enc.w -> ctrl.y,
ctrl.u -> plant.tau_m; each FMU evaluates on getReal after its inputs are set). The same FMUs as
row (2d). Parameters as JSON in argv[1]; prints
`ROW name|what|wall s per run|CPU s per run|phi_m(t_end)|note` (medians; extraction and
imports excluded, instantiation included).
"""

import json
import os
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def load(p):
    out = {}
    for name, kind in p["instances"]:
        path = os.path.join(p["fmu_dir"], kind + ".fmu")
        md = read_model_description(path)
        out[name] = (md, extract(path))
    return out


def run(p, fmus, n):
    s, vr = {}, {}
    for name, (md, unzip) in fmus.items():
        x = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        x.instantiate()
        x.setupExperiment(startTime=0.0)
        x.enterInitializationMode()
        x.exitInitializationMode()
        s[name] = x
        vr[name] = {v.name: v.valueReference for v in md.modelVariables}
    conns = [(s[a], [vr[a][x]], s[b], [vr[b][y]]) for a, x, b, y in p["connections"]]
    order = [s[name] for name, _ in p["instances"]]
    h = p["h"]

    def comm():
        for a, va, b, vb in conns:
            b.setReal(vb, a.getReal(va))

    comm()
    for k in range(n):
        t = 0.0 + k * h
        for x in order:
            x.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        comm()
    phi = s["plant"].getReal([vr["plant"]["phi_m"]])[0]
    for x in order:
        x.terminate()
        x.freeInstance()
    return phi


def main():
    p = json.loads(sys.argv[1])
    n = int(round(p["t_end"] / p["h"]))
    reps = max(3, int(p.get("reps", 10)) // 4)
    n_fmus = len(p["instances"])
    if not all(os.path.exists(os.path.join(p["fmu_dir"], k + ".fmu")) for _, k in p["instances"]):
        print("ROW fmpy-fmus|(4c) FMPy: the %d FMUs|nan|nan||not measured: FMUs missing in %s" % (n_fmus, p["fmu_dir"]))
        return
    fmus = load(p)
    run(p, fmus, n)
    wall, cpu, phi = [], [], None
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        phi = run(p, fmus, n)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    wall.sort()
    cpu.sort()
    print("ROW fmpy-fmus|(4c) FMPy 0.3.32: the %d exported FMUs stepped from a Python master loop (Gauss-Seidel)|"
          "%.6e|%.6e|%.12g|%d doStep + %d getReal/setReal pairs per step"
          % (n_fmus, wall[len(wall) // 2], cpu[len(cpu) // 2], phi, n_fmus, len(p["connections"])))
    sys.stdout.flush()


if __name__ == "__main__":
    main()

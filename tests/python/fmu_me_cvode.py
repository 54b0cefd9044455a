"""FMPy solves a Model Exchange FMU with SUNDIALS CVode (tests/fmu_me.rs).

    python fmu_me_cvode.py JOB.json RESULT.json

JOB.json: {"fmu": path, "stop": T, "h": output interval, "rtol": relative tolerance,
           "outputs": [names], "params": {name: value}}
RESULT.json: {"time": [...], name: [...] for each output, "fmpy": version}: the values at
the output grid 0, h, 2h, ..., T (FMPy's simulate_fmu with fmi_type="ModelExchange",
solver="CVode"; its absolute tolerance is rtol times each state's nominal).
"""

import json
import sys

import fmpy


def main(job_path, out_path):
    job = json.load(open(job_path))
    r = fmpy.simulate_fmu(
        job["fmu"],
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=job["rtol"],
        stop_time=job["stop"],
        output_interval=job["h"],
        output=job["outputs"],
        start_values=job.get("params", {}),
    )
    out = {"fmpy": fmpy.__version__, "time": [float(t) for t in r["time"]]}
    for n in job["outputs"]:
        out[n] = [float(x) for x in r[n]]
    json.dump(out, open(out_path, "w"))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])

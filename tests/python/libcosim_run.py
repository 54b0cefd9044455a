"""Run a system of torsion FMUs in libcosim (libcosimpy) and record outputs.

Driven by tests/fmi_interop.rs:  python libcosim_run.py JOB.json RESULT.json

JOB.json: {"systems": [SYSTEM, ...]}, each SYSTEM
  {"name": ..., "h": 0.001, "steps": 4000,
   "instances": {"ref": ".../Step.fmu", "ctrl": ".../IP.fmu", ...},
   "connections": [["ref", "y", "ctrl", "r"], ...],
   "observe": [["plant", "w_m"], ...]}

libcosim's fixed-step algorithm steps every instance from t_k with the inputs
transferred after the previous step (Jacobi); before the first step it
iterates the initial values through the connections. RESULT.json:
  {"libcosimpy": version, "systems": [{"name": ..., "series":
      {"plant.w_m": [values], "plant.w_m#step": [step numbers k], ...}}, ...]}
(t_k = k h; libcosim counts time in integer nanoseconds).
"""

import json
import sys
from importlib.metadata import version

from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave
from libcosimpy._internal import get_last_error_message


def run(job):
    h_ns = int(round(job["h"] * 1e9))
    steps = job["steps"]
    ex = CosimExecution.from_step_size(step_size=h_ns)
    keep, index, refs = [], {}, {}
    for name, path in job["instances"].items():
        slave = CosimLocalSlave(fmu_path=path, instance_name=name)
        keep.append(slave)
        i = ex.add_local_slave(local_slave=slave)
        if i < 0:
            raise RuntimeError("libcosim could not add %s (%s): %s" % (name, path, get_last_error_message()))
        index[name] = i
        refs[name] = {v.name.decode(): v.reference for v in ex.slave_variables(slave_index=i)}
    for src, out, dst, inp in job["connections"]:
        status = ex.connect_real_variables(index[src], refs[src][out], index[dst], refs[dst][inp])
        if status != 0:  # libcosimc: 0 success, -1 failure
            raise RuntimeError(
                "libcosim could not connect %s.%s -> %s.%s: %s" % (src, out, dst, inp, get_last_error_message())
            )
    obs = CosimObserver.create_time_series()
    ex.add_observer(observer=obs)
    for inst, var in job["observe"]:
        obs.start_time_series(index[inst], refs[inst][var], CosimVariableType.REAL)
    if not ex.step(step_count=steps):
        raise RuntimeError("libcosim execution failed: %s" % get_last_error_message())
    series = {}
    for inst, var in job["observe"]:
        # Samples of steps 0 .. steps (libcosimpy's trimming drops one per call: read in two parts).
        values, step_no = [], []
        for start, count in ((0, steps), (steps, 1)):
            _, n, v = obs.time_series_real_samples(index[inst], refs[inst][var], from_step=start, sample_count=count + 1)
            for a, b in zip(n, v):
                if a not in step_no:
                    step_no.append(a)
                    values.append(b)
        series["%s.%s" % (inst, var)] = values
        series["%s.%s#step" % (inst, var)] = step_no
    return {"name": job["name"], "series": series}


def main():
    job_path, out_path = sys.argv[1], sys.argv[2]
    with open(job_path) as f:
        job = json.load(f)
    log_output_level(CosimLogLevel.WARNING)
    result = {"libcosimpy": version("libcosimpy"), "systems": [run(j) for j in job["systems"]]}
    with open(out_path, "w") as f:
        json.dump(result, f)


if __name__ == "__main__":
    main()

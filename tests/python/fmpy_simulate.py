"""fmpy.simulate_fmu of a list of FMUs, all in one Python process (tests/fmu_end.rs).

    python fmpy_simulate.py JOB.json RESULT.json

JOB.json:  {"runs": [{"name": ..., "path": ".../X.fmu", "output": ["counter", ...],
                      "start_values": {"x0": 2.5}, "stop_time": 10, "output_interval": 0.2}, ...]}
RESULT.json gets, per run name, {"time": [...], "<output>": [...], ...} or {"error": "..."}
(errors are reported, not raised, so one bad FMU does not hide the others).
"""

import json
import sys
import traceback

from fmpy import simulate_fmu


def main(job_path, out_path):
    with open(job_path) as f:
        job = json.load(f)
    result = {}
    for run in job["runs"]:
        try:
            r = simulate_fmu(
                run["path"],
                fmi_type="CoSimulation",
                start_values=run.get("start_values", {}),
                output=run["output"],
                stop_time=run["stop_time"],
                output_interval=run["output_interval"],
            )
            result[run["name"]] = {name: [float(x) for x in r[name]] for name in r.dtype.names}
        except Exception:
            result[run["name"]] = {"error": traceback.format_exc()}
    with open(out_path, "w") as f:
        json.dump(result, f)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])

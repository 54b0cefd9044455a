"""FMPy row of compare's Model Exchange table (`compare --me`): the C oscillator FMU
(x'' = -9 x, x(0) = 1; tests/fmu/me_models.c, MODEL=2) solved by FMPy's SUNDIALS CVode.

Parameters as JSON in argv[1]: {"fmu": path, "t_end": s, "h": output interval, "rtol": r,
"reps": n}. fmpy.simulate_fmu(fmi_type="ModelExchange", solver="CVode",
relative_tolerance=rtol, output_interval=h) on the FMU extracted once (extraction excluded;
reading the model description, instantiation and the output grid included). Prints
`ROW name|what|wall s per run|CPU s per run|max |x - cos 3t||note`, medians over the repetitions.
"""

import json
import math
import shutil
import sys
import time

from fmpy import extract, simulate_fmu


def main():
    p = json.loads(sys.argv[1])
    unzip = extract(p["fmu"])
    try:
        wall, cpu, err = [], [], 0.0
        for _ in range(p["reps"]):
            w0, c0 = time.perf_counter(), time.process_time()
            r = simulate_fmu(unzip, fmi_type="ModelExchange", solver="CVode", relative_tolerance=p["rtol"],
                             stop_time=p["t_end"], output_interval=p["h"], output=["y"])
            cpu.append(time.process_time() - c0)
            wall.append(time.perf_counter() - w0)
            err = max(abs(y - math.cos(3.0 * t)) for t, y in zip(r["time"], r["y"]))
        wall.sort()
        cpu.sort()
        n = len(r["time"])
        print("ROW fmpy-cvode|FMPy simulate_fmu, ModelExchange, CVode|%r|%r|%r|%d output rows" %
              (wall[len(wall) // 2], cpu[len(cpu) // 2], float(err), n))
    finally:
        shutil.rmtree(unzip, ignore_errors=True)


if __name__ == "__main__":
    main()

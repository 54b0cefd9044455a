"""libcosim row of compare (row 3): the IP bench experiment as torsion FMUs of the description's
instances (p["instances"], [name, kind] pairs: ref Step, ctrl IP, enc Encoder, plant TwoMass;
parameters baked at export) in libcosim (libcosimpy 0.0.6), its fixed-step algorithm at the 1 ms
base step, connected as the description (p["connections"]).
libcosim's fixed-step algorithm is Jacobi-type (outputs of the previous step), so the trajectory
compares with torsion's master under Coupling::Jacobi (row master-jacobi), not Gauss-Seidel.
Parameters as JSON in argv[1]. Prints `ROW name|what|wall s|CPU s|phi_m(t_end)|note`.
"""

import json
import os
import sys
import time

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave



def run(p):
    ex = CosimExecution.from_step_size(step_size=int(round(p["h"] * 1e9)))
    idx = {}
    for b, kind in p["instances"]:
        slave = CosimLocalSlave(fmu_path=os.path.join(p["fmu_dir"], kind + ".fmu"), instance_name=b)
        idx[b] = ex.add_local_slave(local_slave=slave)
    vr = {b: {v.name.decode() if isinstance(v.name, bytes) else v.name: v.reference
              for v in ex.slave_variables(idx[b])} for b, _ in p["instances"]}
    for s, so, d, di in p["connections"]:
        ex.connect_real_variables(idx[s], vr[s][so], idx[d], vr[d][di])
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    ok = ex.simulate_until(target_time=int(round(p["t_end"] * 1e9)))
    if not ok:
        raise RuntimeError("libcosim simulate_until failed")
    return obs.last_real_values(slave_index=idx["plant"], variable_references=[vr["plant"]["phi_m"]])[0]


def main():
    p = json.loads(sys.argv[1])
    missing = [k for _, k in p["instances"] if not os.path.exists(os.path.join(p["fmu_dir"], k + ".fmu"))]
    if missing:
        print("ROW libcosim|(3) libcosim|nan|nan||not measured: FMUs missing: %s" % ", ".join(missing))
        return
    if int(p.get("reps", 10)) == 0:  # one run, no timing (for valgrind --tool=callgrind)
        print("phi_m", run(p))
        return
    reps = max(3, int(p.get("reps", 10)) // 4)
    run(p)
    wall, cpu, phi = [], [], None
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        phi = run(p)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    wall.sort()
    cpu.sort()
    print("ROW libcosim|(3) libcosim (libcosimpy 0.0.6): %d torsion FMUs, fixed-step algorithm|%.6e|%.6e|%.12g|"
          "CPU of all libcosim threads; compare phi_m with master-jacobi"
          % (len(p["instances"]), wall[len(wall) // 2], cpu[len(cpu) // 2], phi))
    sys.stdout.flush()


if __name__ == "__main__":
    main()

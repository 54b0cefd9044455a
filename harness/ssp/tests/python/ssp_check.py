"""Check a torsion-exported .ssp with other tools (driven by harness/ssp/tests/ssp_interop.rs).

    python ssp_check.py JOB.json RESULT.json

JOB.json: {"validate": [SSD or SSP paths], "read": [SSP paths], "libcosim": [RUN, ...], "fmpy": [RUN, ...]}
RUN: {"ssp": path, "steps": N, "h": base step (s), "observe": [["comp", "var"], ...]}

- validate: lxml against FMPy's SSP 1.0 schemas (fmpy/ssp/schema/SystemStructureDescription.xsd);
  result {"path": [problems]} (empty list = valid).
- read: fmpy.ssp.ssd.read_ssd(ssp); result {"path": [component names]}.
- libcosim: CosimExecution.from_ssp_file(ssp) — everything (components, bindings, connections,
  base step, per-component step size hints) comes from the .ssp; steps N base steps; series of
  the observed variables at steps 0..N, like tests/python/libcosim_run.py.
- fmpy: fmpy.ssp.simulation.simulate_ssp with step_size = h. FMPy ignores the SSD's parameter
  bindings, so they are read from the SSD here and passed as its `parameter_set` (names
  prefixed with the component); it has no per-component step sizes. Its result rows hold the
  connector values after the step from row time t, i.e. the values at t + h.
"""

import json
import os
import sys
import zipfile

from lxml import etree


def ssd_bytes(path):
    if path.endswith(".ssp"):
        with zipfile.ZipFile(path) as z:
            return z.read("SystemStructure.ssd")
    with open(path, "rb") as f:
        return f.read()


def validate(paths):
    import fmpy

    schema_dir = os.path.join(os.path.dirname(fmpy.__file__), "ssp", "schema")
    schema = etree.XMLSchema(etree.parse(os.path.join(schema_dir, "SystemStructureDescription.xsd")))
    out = {}
    for p in paths:
        doc = etree.fromstring(ssd_bytes(p))
        ok = schema.validate(doc)
        out[p] = [] if ok else [str(e) for e in schema.error_log]
    return out


def libcosim(run):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message

    ex = CosimExecution.from_ssp_file(ssp_path=run["ssp"])
    if ex is None:
        raise RuntimeError("libcosim could not load %s: %s" % (run["ssp"], get_last_error_message()))
    steps = run["steps"]
    index, refs = {}, {}
    for info in ex.slave_infos():
        name = info.name.decode()
        index[name] = info.index
        refs[name] = {v.name.decode(): v.reference for v in ex.slave_variables(slave_index=info.index)}
    obs = CosimObserver.create_time_series()
    ex.add_observer(observer=obs)
    for inst, var in run["observe"]:
        obs.start_time_series(index[inst], refs[inst][var], CosimVariableType.REAL)
    if not ex.step(step_count=steps):
        raise RuntimeError("libcosim execution failed: %s" % get_last_error_message())
    series = {}
    for inst, var in run["observe"]:
        values, step_no = [], []
        for start, count in ((0, steps), (steps, 1)):
            _, n, v = obs.time_series_real_samples(index[inst], refs[inst][var], from_step=start, sample_count=count + 1)
            for a, b in zip(n, v):
                if a not in step_no:
                    step_no.append(a)
                    values.append(b)
        series["%s.%s" % (inst, var)] = values
        series["%s.%s#step" % (inst, var)] = step_no
    return {"ssp": run["ssp"], "series": series}


def bindings(ssd):
    """The inline parameter bindings of the SSD as FMPy parameters named comp.var."""
    from fmpy.ssp.ssd import Parameter, ParameterSet

    ns = {
        "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
        "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    }
    root = etree.fromstring(ssd)
    params = []
    for comp in root.iterfind(".//ssd:Component", ns):
        for p in comp.iterfind(".//ssv:Parameter", ns):
            v = p[0]
            text = v.get("value")
            kind = etree.QName(v).localname
            value = float(text) if kind == "Real" else (text == "true" if kind == "Boolean" else int(text))
            params.append(Parameter(name="%s.%s" % (comp.get("name"), p.get("name")), type=kind, value=value))
    ps = ParameterSet()
    ps.parameters = params
    return ps


def fmpy_run(run):
    from fmpy.ssp.simulation import simulate_ssp

    h, steps = run["h"], run["steps"]
    res = simulate_ssp(run["ssp"], stop_time=steps * h, step_size=h, parameter_set=bindings(ssd_bytes(run["ssp"])))
    series = {}
    for inst, var in run["observe"]:
        series["%s.%s" % (inst, var)] = [float(x) for x in res["%s.%s" % (inst, var)]]
    return {"ssp": run["ssp"], "rows": len(res), "series": series}


def main():
    job_path, out_path = sys.argv[1], sys.argv[2]
    with open(job_path) as f:
        job = json.load(f)
    from importlib.metadata import version

    out = {"libcosimpy": version("libcosimpy"), "fmpy": version("fmpy")}
    if job.get("validate"):
        out["validate"] = validate(job["validate"])
    if job.get("read"):
        from fmpy.ssp.ssd import read_ssd

        out["read"] = {p: [c.name for c in read_ssd(p).system.elements] for p in job["read"]}
    if job.get("libcosim"):
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

        log_output_level(CosimLogLevel.WARNING)
        out["libcosim"] = [libcosim(r) for r in job["libcosim"]]
    if job.get("fmpy"):
        out["fmpy"] = [fmpy_run(r) for r in job["fmpy"]]
    with open(out_path, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()

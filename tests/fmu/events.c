/* Two small Co-Simulation FMUs written by hand for tests/fmu_end.rs, after the Reference FMUs
 * (modelica/Reference-FMUs) of the same names:
 *
 *   -DMODEL_STAIR  Stair: an Integer output `counter` (vr 1, initial="exact", start 1) that a fixed
 *                  solver step of 0.2 s advances by one at every full second; when it reaches 10
 *                  (t = 9 s) the FMU ends the simulation. FMI 2: fmi2DoStep returns fmi2Discard,
 *                  fmi2GetBooleanStatus(fmi2Terminated) is true and fmi2GetRealStatus(
 *                  fmi2LastSuccessfulTime) is the time reached; FMI 3: fmi3DoStep sets
 *                  terminateSimulation (lastSuccessfulTime: the time reached).
 *   -DMODEL_VDP    Van der Pol: outputs x0 (vr 1, initial="exact", start 2) and x1 (vr 3,
 *                  initial="approx", start 0), dx0/dt = x1, dx1/dt = mu (1 - x0^2) x1 - x0,
 *                  parameter mu (vr 5, start 1), explicit Euler with a fixed solver step of 1e-3 s;
 *                  a calculated output e = x0^2 + x1^2 (vr 4);
 *                  a String parameter `label` (vr 6) that torsion cannot exchange.
 *
 * Built by the test with `cc -shared -fPIC` against FMPy's FMI headers as FMI 2.0
 * (-DFMI_VERSION=2) or FMI 3.0 (-DFMI_VERSION=3, with tests/fmu/fmi3_stubs.c), the GUID /
 * instantiation token passed as -DTOKEN="...", over the shared layer tests/fmu/cs_layer.c. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <float.h>

typedef struct {
    double t, t0;
    long n; /* fixed solver steps since t0: t = t0 + n * DT */
#ifdef MODEL_STAIR
    int counter;
    double next_event;
#else
    double x0, x1, mu;
#endif
    int terminated;
} Model;

#ifdef MODEL_STAIR
#define DT 0.2
static void defaults(Model *m) { memset(m, 0, sizeof *m); m->counter = 1; m->next_event = 1.0; }
/* One fixed solver step, then the time event (Reference-FMUs Stair: eventUpdate). */
static void solver_step(Model *m) {
    const double eps = (1.0 + fabs(m->t)) * DBL_EPSILON;
    m->t = m->t0 + DT * (double)++m->n;
    if (m->t + eps >= m->next_event) {
        m->counter++;
        m->next_event += 1.0;
    }
    m->terminated = m->counter >= 10;
}
#else
#define DT 1e-3
static void defaults(Model *m) { memset(m, 0, sizeof *m); m->x0 = 2.0; m->x1 = 0.0; m->mu = 1.0; }
static void solver_step(Model *m) {
    double d0 = m->x1, d1 = m->mu * (1.0 - m->x0 * m->x0) * m->x1 - m->x0;
    m->x0 += DT * d0;
    m->x1 += DT * d1;
    m->t = m->t0 + DT * (double)++m->n;
}
#endif

/* Advance to t + h in fixed solver steps; stop early when the model terminates. */
static void advance(Model *m, double t, double h) {
    const double end = t + h;
    while (!m->terminated && m->t + DT < end + 1e-9 * DT) solver_step(m);
}

static int get_real(const Model *m, unsigned vr, double *x) {
#ifdef MODEL_STAIR
    (void)m; (void)vr; (void)x; return 0;
#else
    switch (vr) {
    case 1: *x = m->x0; return 1; case 3: *x = m->x1; return 1; case 5: *x = m->mu; return 1;
    case 4: *x = m->x0 * m->x0 + m->x1 * m->x1; return 1;
    default: return 0;
    }
#endif
}
static int set_real(Model *m, unsigned vr, double x) {
#ifdef MODEL_STAIR
    (void)m; (void)vr; (void)x; return 0;
#else
    switch (vr) {
    case 1: m->x0 = x; return 1; case 3: m->x1 = x; return 1; case 5: m->mu = x; return 1;
    default: return 0;
    }
#endif
}
static int get_int(const Model *m, unsigned vr, int *x) {
#ifdef MODEL_STAIR
    if (vr == 1) { *x = m->counter; return 1; }
#else
    (void)m; (void)x;
#endif
    (void)vr; return 0;
}
static int set_int(Model *m, unsigned vr, int x) {
#ifdef MODEL_STAIR
    if (vr == 1) { m->counter = x; return 1; }
#else
    (void)m; (void)x;
#endif
    (void)vr; return 0;
}

static int get_bool(const Model *m, unsigned vr, int *x) { (void)m; (void)vr; (void)x; return 0; }

typedef struct {
    Model m;
    char name[128];
} Inst;

/* ───────────────────────────── FMI 2.0 ───────────────────────────── */
#if FMI_VERSION == 2
#include "fmi2Functions.h"

static int get_string(const Model *m, unsigned vr, const char **x) {
    (void)m;
    if (vr != 6) return 0;
    *x = "vdp"; return 1;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat; return fmi2OK;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    Inst *s;
    (void)res; (void)visible; (void)logging; (void)cb;
    if (type != fmi2CoSimulation || strcmp(guid, TOKEN) != 0) return NULL;
    s = (Inst *)calloc(1, sizeof(Inst));
    if (!s) return NULL;
    defaults(&s->m);
    strncpy(s->name, name, sizeof s->name - 1);
    return s;
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real stop) {
    Model *m = &((Inst *)c)->m;
    (void)td; (void)tol; (void)sd; (void)stop; m->t = m->t0 = t0; return fmi2OK;
}
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    Model *m = &((Inst *)c)->m;
    (void)noSet;
    if (m->terminated) return fmi2Error;
    advance(m, t, h);
    return m->terminated ? fmi2Discard : fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    if (k != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Inst *)c)->m.t; return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    if (k != fmi2Terminated) return fmi2Discard;
    *v = ((Inst *)c)->m.terminated ? fmi2True : fmi2False; return fmi2OK;
}
#endif

/* ───────────────────────────── FMI 3.0 ───────────────────────────── */
#if FMI_VERSION == 3
#include "fmi3Functions.h"

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    (void)c; (void)on; (void)n; (void)cat; return fmi3OK;
}
fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean eventMode, fmi3Boolean early, const fmi3ValueReference req[], size_t nreq,
    fmi3InstanceEnvironment env, fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback upd) {
    Inst *s;
    (void)res; (void)visible; (void)logging; (void)eventMode; (void)early; (void)req; (void)nreq; (void)env;
    (void)log; (void)upd;
    if (strcmp(token, TOKEN) != 0) return NULL;
    s = (Inst *)calloc(1, sizeof(Inst));
    if (!s) return NULL;
    defaults(&s->m);
    strncpy(s->name, name, sizeof s->name - 1);
    return s;
}
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 stop) {
    Model *m = &((Inst *)c)->m;
    (void)td; (void)tol; (void)sd; (void)stop; m->t = m->t0 = t0; return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet, fmi3Boolean *event,
                      fmi3Boolean *term, fmi3Boolean *early, fmi3Float64 *last) {
    Model *m = &((Inst *)c)->m;
    (void)noSet;
    *event = fmi3False; *early = fmi3False;
    if (m->terminated) return fmi3Error;
    advance(m, t, h);
    *term = m->terminated ? fmi3True : fmi3False;
    *last = m->t;
    return fmi3OK;
}
#endif

#include "cs_layer.c"

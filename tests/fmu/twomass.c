/* A small Co-Simulation FMU written by hand for tests/fmu_import.rs: a two-mass
 * plant (motor inertia Jm, load inertia Jl, shaft Ks, bs) integrated with
 * n_sub symplectic-Euler substeps per communication step.
 *
 * Built by the test with `cc -shared -fPIC` against FMPy's FMI headers as FMI 2.0
 * (-DFMI_VERSION=2) or FMI 3.0 (-DFMI_VERSION=3), with the GUID / instantiation
 * token passed as -DTOKEN="...", over the shared layer tests/fmu/cs_layer.c
 * (the FMU state is a copy of the model). Faults for the bad-FMU tests:
 *   -DFAULT_NULL   instantiate logs a message and returns NULL;
 *   -DOMIT_DOSTEP  the doStep function is not compiled in;
 *   parameter fail_at: doStep returns Error (with a log message) once t >= fail_at;
 *   -DFAULT=SEGV|ABORT|EXIT|SPIN|ALLOC|BUS  (tests/fmu_isolate.rs) instead, once t >= fail_at, doStep
 *   dereferences NULL, calls abort(), calls exit(3), spins forever, allocates and touches
 *   memory without bound (writing through the NULL that malloc finally returns), or reads a
 *   page of an empty file mapped into memory (SIGBUS; the file is tmpfile()'s, never named);
 *   -DCHATTY  every doStep writes a line to stdout and to stderr;
 *   -DLOG_BYTES=N  (FMI 2) the fail_at message carries N more bytes ('x').
 *
 * Value references: 0 Jm, 1 Jl, 2 Ks, 3 bs, 4 n_sub (Integer), 5 fail_at,
 * 6 tau (input), 7 w_m, 8 phi_m, 9 w_l, 10 phi_l, 11 tau_s, 12 p = tau*w_m
 * (feedthrough from tau), 13 moving (Boolean local), 14 label (String parameter). */
#ifdef FAULT
#define _POSIX_C_SOURCE 200809L /* fileno */
#include <sys/mman.h>
#endif
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <stdio.h>

#define FAULT_SEGV 1
#define FAULT_ABORT 2
#define FAULT_EXIT 3
#define FAULT_SPIN 4
#define FAULT_ALLOC 5
#define FAULT_BUS 6
#define FAULT_CAT(x) FAULT_##x
#define FAULT_KIND(x) FAULT_CAT(x)

#ifdef FAULT
/* The fault of -DFAULT=..., at doStep once t >= fail_at. */
static void fault(void) {
    volatile int *volatile null = 0; /* volatile: the compiler may not drop the dereference as undefined */
    switch (FAULT_KIND(FAULT)) {
    case FAULT_SEGV: *null = 1; break;
    case FAULT_ABORT: abort();
    case FAULT_EXIT: exit(3);
    case FAULT_SPIN: for (volatile unsigned long i = 0;; i++) {} break;
    case FAULT_ALLOC:
        for (;;) {
            volatile char *volatile p = (volatile char *)malloc(64u << 20);
            for (size_t i = 0; i < (64u << 20); i += 4096) p[i] = 1; /* p == NULL at the bound: SIGSEGV */
        }
    case FAULT_BUS: {
        FILE *f = tmpfile();
        void *m = f ? mmap(NULL, 4096, PROT_READ, MAP_SHARED, fileno(f), 0) : MAP_FAILED;
        if (m != MAP_FAILED) (void)*(volatile char *)m; /* beyond the end of the file: SIGBUS */
        break;
    }
    }
}
#endif

typedef struct {
    double Jm, Jl, Ks, bs, fail_at, tau;
    int n_sub;
    double wm, pm, wl, pl;
    double t;
} Model;

typedef void (*LogFn)(void *self, int status, const char *category, const char *message);

typedef struct {
    Model m;
    void *env;
    char name[128];
    int logging;
#if FMI_VERSION == 2
    const void *cb;
#else
    void *log3;
#endif
} Inst;

static void defaults(Model *m) {
    m->Jm = 4e-3; m->Jl = 6e-3; m->Ks = 2.45; m->bs = 0.0; m->fail_at = 1e300; m->tau = 0.0;
    m->n_sub = 4; m->wm = m->pm = m->wl = m->pl = 0.0; m->t = 0.0;
}

static double tau_s(const Model *m) { return m->Ks * (m->pm - m->pl) + m->bs * (m->wm - m->wl); }

static int get_real(const Model *m, unsigned vr, double *x) {
    switch (vr) {
    case 0: *x = m->Jm; return 1; case 1: *x = m->Jl; return 1; case 2: *x = m->Ks; return 1;
    case 3: *x = m->bs; return 1; case 5: *x = m->fail_at; return 1; case 6: *x = m->tau; return 1;
    case 7: *x = m->wm; return 1; case 8: *x = m->pm; return 1; case 9: *x = m->wl; return 1;
    case 10: *x = m->pl; return 1; case 11: *x = tau_s(m); return 1; case 12: *x = m->tau * m->wm; return 1;
    default: return 0;
    }
}

static int set_real(Model *m, unsigned vr, double x) {
    switch (vr) {
    case 0: m->Jm = x; return 1; case 1: m->Jl = x; return 1; case 2: m->Ks = x; return 1;
    case 3: m->bs = x; return 1; case 5: m->fail_at = x; return 1; case 6: m->tau = x; return 1;
    default: return 0;
    }
}

static int get_int(const Model *m, unsigned vr, int *x) {
    if (vr != 4) return 0;
    *x = m->n_sub; return 1;
}
static int set_int(Model *m, unsigned vr, int x) {
    if (vr != 4) return 0;
    m->n_sub = x; return 1;
}
static int get_bool(const Model *m, unsigned vr, int *x) {
    if (vr != 13) return 0;
    *x = fabs(m->wm) > 0.0; return 1;
}

#ifndef OMIT_DOSTEP
static void step(Model *m, double h) {
    int i;
    double dt = h / m->n_sub;
    for (i = 0; i < m->n_sub; i++) {
        double ts = tau_s(m);
        m->wm += dt * (m->tau - ts) / m->Jm;
        m->wl += dt * ts / m->Jl;
        m->pm += dt * m->wm;
        m->pl += dt * m->wl;
    }
}
#endif

/* ───────────────────────────── FMI 2.0 ───────────────────────────── */
#if FMI_VERSION == 2
#include "fmi2Functions.h"

static int get_string(const Model *m, unsigned vr, const char **x) {
    (void)m;
    if (vr != 14) return 0;
    *x = "plant"; return 1;
}

static void say(Inst *s, fmi2Status st, const char *msg) {
    const fmi2CallbackFunctions *cb = (const fmi2CallbackFunctions *)s->cb;
    if (cb && cb->logger) cb->logger(cb->componentEnvironment, s->name, st, st == fmi2OK ? "logAll" : "logStatusError", "%s", msg);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)n; (void)cat; ((Inst *)c)->logging = on; return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    Inst *s;
    (void)res; (void)visible;
    if (type != fmi2CoSimulation || !cb) return NULL;
#ifdef FAULT_NULL
    cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError", "refusing to instantiate %s (built with FAULT_NULL)", name);
    return NULL;
#endif
    if (strcmp(guid, TOKEN) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError", "GUID mismatch: got %s, this binary is %s", guid, TOKEN);
        return NULL;
    }
    s = (Inst *)calloc(1, sizeof(Inst));
    if (!s) return NULL;
    defaults(&s->m);
    strncpy(s->name, name, sizeof s->name - 1);
    s->cb = cb;
    s->logging = logging;
    if (logging) say(s, fmi2OK, "instantiated");
    return s;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real stop) {
    (void)td; (void)tol; (void)sd; (void)stop; ((Inst *)c)->m.t = t0; return fmi2OK;
}
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Inst *s = (Inst *)c;
    if (s->m.n_sub < 1) { say(s, fmi2Error, "n_sub must be >= 1"); return fmi2Error; }
    return fmi2OK;
}

#ifndef OMIT_DOSTEP
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    Inst *s = (Inst *)c;
    (void)noSet;
#ifdef CHATTY
    printf("twomass_c: doStep at t = %g\n", t); fflush(stdout);
    fprintf(stderr, "twomass_c: stderr at t = %g\n", t);
#endif
#ifdef FAULT
    if (t >= s->m.fail_at) fault();
#endif
    if (t >= s->m.fail_at) {
        const fmi2CallbackFunctions *cb = (const fmi2CallbackFunctions *)s->cb;
#ifdef LOG_BYTES
        char *pad = (char *)malloc(LOG_BYTES + 1);
        if (pad) { memset(pad, 'x', LOG_BYTES); pad[LOG_BYTES] = 0; }
        cb->logger(cb->componentEnvironment, s->name, fmi2Error, "logStatusError", "doStep at t = %g: fail_at = %g reached %s",
            t, s->m.fail_at, pad ? pad : "");
        free(pad);
#else
        cb->logger(cb->componentEnvironment, s->name, fmi2Error, "logStatusError", "doStep at t = %g: fail_at = %g reached", t, s->m.fail_at);
#endif
        return fmi2Error;
    }
    step(&s->m, h);
    s->m.t = t + h;
    return fmi2OK;
}
#endif
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) { (void)c; (void)k; (void)v; return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) { (void)c; (void)k; (void)v; return fmi2Discard; }
#endif

/* ───────────────────────────── FMI 3.0 ───────────────────────────── */
#if FMI_VERSION == 3
#include "fmi3Functions.h"

static void say3(Inst *s, fmi3Status st, const char *msg) {
    if (s->log3) ((fmi3LogMessageCallback)s->log3)(s->env, st, st == fmi3OK ? "logEvents" : "logStatusError", msg);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    (void)n; (void)cat; ((Inst *)c)->logging = on; return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean eventMode, fmi3Boolean early, const fmi3ValueReference req[], size_t nreq,
    fmi3InstanceEnvironment env, fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback upd) {
    Inst *s;
    (void)res; (void)visible; (void)eventMode; (void)early; (void)req; (void)nreq; (void)upd;
#ifdef FAULT_NULL
    if (log) log(env, fmi3Error, "logStatusError", "refusing to instantiate (built with FAULT_NULL)");
    return NULL;
#endif
    if (strcmp(token, TOKEN) != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "instantiationToken mismatch");
        return NULL;
    }
    s = (Inst *)calloc(1, sizeof(Inst));
    if (!s) return NULL;
    defaults(&s->m);
    strncpy(s->name, name, sizeof s->name - 1);
    s->env = env; s->log3 = (void *)log; s->logging = logging;
    if (logging) say3(s, fmi3OK, "instantiated");
    return s;
}
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 stop) {
    (void)td; (void)tol; (void)sd; (void)stop; ((Inst *)c)->m.t = t0; return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Inst *s = (Inst *)c;
    if (s->m.n_sub < 1) { say3(s, fmi3Error, "n_sub must be >= 1"); return fmi3Error; }
    return fmi3OK;
}

#ifndef OMIT_DOSTEP
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet, fmi3Boolean *event,
                      fmi3Boolean *term, fmi3Boolean *early, fmi3Float64 *last) {
    Inst *s = (Inst *)c;
    (void)noSet;
    *event = fmi3False; *term = fmi3False; *early = fmi3False; *last = t;
#ifdef FAULT
    if (t >= s->m.fail_at) fault();
#endif
    if (t >= s->m.fail_at) { say3(s, fmi3Error, "doStep: fail_at reached"); return fmi3Error; }
    step(&s->m, h);
    s->m.t = t + h; *last = t + h;
    return fmi3OK;
}
#endif

#endif

#define FMU_STATE_COPY
#include "cs_layer.c"

/* The FMI 2.0 and 3.0 Co-Simulation functions that the scalar test models share
 * (tests/fmu/twomass.c, tests/fmu/events.c), after the Reference-FMUs: one file per model
 * over one FMI layer. A model file defines, then #includes this file once, after its own
 * FMI 2 or FMI 3 functions' header (fmi2Functions.h or fmi3Functions.h, by FMI_VERSION):
 *
 *   typedef struct { Model m; ... } Inst;    an instance, its model in the field `m`
 *   static void defaults(Model *m);          the start values (Instantiate and Reset)
 *   static int get_real(const Model *, unsigned vr, double *x);   1: vr is a Real/Float64
 *   static int set_real(Model *, unsigned vr, double x);
 *   static int get_int(const Model *, unsigned vr, int *x);       Integer/Int32
 *   static int set_int(Model *, unsigned vr, int x);
 *   static int get_bool(const Model *, unsigned vr, int *x);      Boolean (no setter: none is settable)
 *   static int get_string(const Model *, unsigned vr, const char **x);  FMI 2 String (none is settable;
 *                                            FMI 3 strings are tests/fmu/fmi3_stubs.c's errors)
 *   -DFMU_STATE_COPY   the FMU state is a copy of the Model (else getting a state is an error)
 *
 * A hook returns 0 for a value reference the model has not (of that type): the call is then
 * fmi2Error / fmi3Error; a call with no value references is fine. The model file writes the rest:
 * instantiation, the experiment's start, leaving initialization, doStep, debug logging and
 * (FMI 2) the Real and Boolean status. Other FMI 3 types have no variables here (their calls
 * with value references are errors); FMI 3 is linked with tests/fmu/fmi3_stubs.c. */

#define ALL(n, call)                                                                                             \
    do {                                                                                                         \
        size_t i_;                                                                                               \
        for (i_ = 0; i_ < (n); i_++)                                                                             \
            if (!(call)) return ERR_;                                                                            \
        return OK_;                                                                                              \
    } while (0)

/* ───────────────────────────── FMI 2.0 ───────────────────────────── */
#if FMI_VERSION == 2
#define OK_ fmi2OK
#define ERR_ fmi2Error
#define MODEL(c) (&((Inst *)(c))->m)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { defaults(MODEL(c)); return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    ALL(n, get_real(MODEL(c), vr[i_], &v[i_]));
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    ALL(n, set_real(MODEL(c), vr[i_], v[i_]));
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    ALL(n, get_int(MODEL(c), vr[i_], &v[i_]));
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    ALL(n, set_int(MODEL(c), vr[i_], v[i_]));
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    ALL(n, get_bool(MODEL(c), vr[i_], &v[i_]));
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v; return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    ALL(n, get_string(MODEL(c), vr[i_], &v[i_]));
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)c; (void)vr; (void)v; return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error;
}
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { (void)c; (void)k; (void)v; return fmi2Discard; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { (void)c; (void)k; (void)v; return fmi2Discard; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { (void)c; (void)k; (void)v; return fmi2Discard; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz; return fmi2Error;
}

#ifdef FMU_STATE_COPY
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) {
    Model *m = (Model *)malloc(sizeof(Model));
    if (!m) return fmi2Error;
    *m = *MODEL(c); *st = m; return fmi2OK;
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) { *MODEL(c) = *(Model *)st; return fmi2OK; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) { (void)c; free(*st); *st = NULL; return fmi2OK; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *n) { (void)c; (void)st; *n = sizeof(Model); return fmi2OK; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t n) {
    (void)c; if (n != sizeof(Model)) return fmi2Error; memcpy(b, st, n); return fmi2OK;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *st) {
    Model *m; (void)c;
    if (n != sizeof(Model)) return fmi2Error;
    m = (Model *)malloc(sizeof(Model)); if (!m) return fmi2Error;
    memcpy(m, b, n); *st = m; return fmi2OK;
}
#else
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) { (void)c; (void)st; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) { (void)c; (void)st; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) { (void)c; (void)st; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *n) { (void)c; (void)st; (void)n; return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t n) {
    (void)c; (void)st; (void)b; (void)n; return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *st) {
    (void)c; (void)b; (void)n; (void)st; return fmi2Error;
}
#endif
#endif

/* ───────────────────────────── FMI 3.0 ───────────────────────────── */
#if FMI_VERSION == 3
#define OK_ fmi3OK
#define ERR_ fmi3Error
#define MODEL(c) (&((Inst *)(c))->m)

const char *fmi3GetVersion(void) { return fmi3Version; }
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3Terminate(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { defaults(MODEL(c)); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    (void)nv; ALL(n, get_real(MODEL(c), vr[i_], &v[i_]));
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[], size_t nv) {
    (void)nv; ALL(n, set_real(MODEL(c), vr[i_], v[i_]));
}
fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Int32 v[], size_t nv) {
    (void)nv; ALL(n, get_int(MODEL(c), vr[i_], &v[i_]));
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 v[], size_t nv) {
    (void)nv; ALL(n, set_int(MODEL(c), vr[i_], v[i_]));
}
fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Boolean v[], size_t nv) {
    int b = 0;
    (void)nv; ALL(n, (get_bool(MODEL(c), vr[i_], &b) ? (v[i_] = b != 0, 1) : 0));
}
#define NONE_GET(T, N) fmi3Status fmi3Get##N(fmi3Instance c, const fmi3ValueReference vr[], size_t n, T v[], size_t nv) { \
    (void)c; (void)vr; (void)v; (void)nv; return n == 0 ? fmi3OK : fmi3Error; }
#define NONE_SET(T, N) fmi3Status fmi3Set##N(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const T v[], size_t nv) { \
    (void)c; (void)vr; (void)v; (void)nv; return n == 0 ? fmi3OK : fmi3Error; }
NONE_GET(fmi3Float32, Float32) NONE_SET(fmi3Float32, Float32)
NONE_GET(fmi3Int8, Int8) NONE_SET(fmi3Int8, Int8)
NONE_GET(fmi3UInt8, UInt8) NONE_SET(fmi3UInt8, UInt8)
NONE_GET(fmi3Int16, Int16) NONE_SET(fmi3Int16, Int16)
NONE_GET(fmi3UInt16, UInt16) NONE_SET(fmi3UInt16, UInt16)
NONE_GET(fmi3UInt32, UInt32) NONE_SET(fmi3UInt32, UInt32)
NONE_GET(fmi3Int64, Int64) NONE_SET(fmi3Int64, Int64)
NONE_GET(fmi3UInt64, UInt64) NONE_SET(fmi3UInt64, UInt64)
NONE_SET(fmi3Boolean, Boolean)

#ifdef FMU_STATE_COPY
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *st) {
    Model *m = (Model *)malloc(sizeof(Model));
    if (!m) return fmi3Error;
    *m = *MODEL(c); *st = m; return fmi3OK;
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState st) { *MODEL(c) = *(Model *)st; return fmi3OK; }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *st) { (void)c; free(*st); *st = NULL; return fmi3OK; }
#else
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *st) { (void)c; (void)st; return fmi3Error; }
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState st) { (void)c; (void)st; return fmi3Error; }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *st) { (void)c; (void)st; return fmi3Error; }
#endif
#endif

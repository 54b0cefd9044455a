/* Feedthrough as an FMI 3.0 Co-Simulation FMU, after the Reference-FMUs' Feedthrough: every
 * output is its input, one pair per type (Float32, Float64, Int8 … UInt64, Boolean), plus
 * arrays (tests/fmi3_foreign.rs, docs/fmi.md "Arrays"):
 *   Float64_array_output[3] = Float64_array_input[3];
 *   scaled[i] = gains[i] · Float64_continuous_input, gains a Float64 parameter array, start 1 2 3;
 *   counts[j] = Int32_input + j (j = 1 … n), an Int32 array whose extent is the structural
 *   parameter n (UInt64, start 2);
 *   big = 9007199254740993 = 2^53 + 1, an Int64 parameter (start exact), and
 *   wide = big - 1 + Int64_input, an Int64 output (2^53 + 1 when Int64_input = 1).
 * Built by tests/fmi3_foreign.rs with the layer tests/fmu/fmi3_layer.c. */
#include <string.h>
#include "fmi3_layer.h"

typedef struct {
    float f32_in, f32_out;
    double f64_fixed, f64_tunable, f64_in, f64_out, f64_d_in, f64_d_out;
    int8_t i8_in, i8_out;
    uint8_t u8_in, u8_out;
    int16_t i16_in, i16_out;
    uint16_t u16_in, u16_out;
    int32_t i32_in, i32_out;
    uint32_t u32_in, u32_out;
    int64_t i64_in, i64_out;
    uint64_t u64_in, u64_out;
    bool b_in, b_out;
    uint64_t n;
    double arr_in[3], arr_out[3], gains[3], scaled[3];
    int32_t counts[2];
    int64_t big, wide;
} Model;

#define V(vr, t, f, n) {vr, t, offsetof(Model, f), n}
static const VarDef VARS[] = {
    V(1, T_F32, f32_in, 1), V(2, T_F32, f32_out, 1),
    V(5, T_F64, f64_fixed, 1), V(6, T_F64, f64_tunable, 1),
    V(7, T_F64, f64_in, 1), V(8, T_F64, f64_out, 1), V(9, T_F64, f64_d_in, 1), V(10, T_F64, f64_d_out, 1),
    V(11, T_I8, i8_in, 1), V(12, T_I8, i8_out, 1), V(13, T_U8, u8_in, 1), V(14, T_U8, u8_out, 1),
    V(15, T_I16, i16_in, 1), V(16, T_I16, i16_out, 1), V(17, T_U16, u16_in, 1), V(18, T_U16, u16_out, 1),
    V(19, T_I32, i32_in, 1), V(20, T_I32, i32_out, 1), V(21, T_U32, u32_in, 1), V(22, T_U32, u32_out, 1),
    V(23, T_I64, i64_in, 1), V(24, T_I64, i64_out, 1), V(25, T_U64, u64_in, 1), V(26, T_U64, u64_out, 1),
    V(27, T_BOOL, b_in, 1), V(28, T_BOOL, b_out, 1),
    V(30, T_U64, n, 1), V(31, T_F64, arr_in, 3), V(32, T_F64, arr_out, 3), V(33, T_F64, gains, 3),
    V(34, T_F64, scaled, 3), V(35, T_I32, counts, 2), V(36, T_I64, big, 1),
    V(37, T_I64, wide, 1),
};

static void model_defaults(Model *m) {
    memset(m, 0, sizeof *m);
    m->n = 2;
    m->gains[0] = 1.0; m->gains[1] = 2.0; m->gains[2] = 3.0;
    m->big = 9007199254740993LL;
}

static void model_calc(Model *m) {
    int i;
    m->f32_out = m->f32_in; m->f64_out = m->f64_in; m->f64_d_out = m->f64_d_in;
    m->i8_out = m->i8_in; m->u8_out = m->u8_in; m->i16_out = m->i16_in; m->u16_out = m->u16_in;
    m->i32_out = m->i32_in; m->u32_out = m->u32_in; m->i64_out = m->i64_in; m->u64_out = m->u64_in;
    m->b_out = m->b_in;
    for (i = 0; i < 3; i++) { m->arr_out[i] = m->arr_in[i]; m->scaled[i] = m->gains[i] * m->f64_in; }
    for (i = 0; i < 2; i++) m->counts[i] = m->i32_in + i + 1;
    m->wide = m->big - 1 + m->i64_in;
}

static void model_step(Model *m, double t, double h) { (void)t; (void)h; model_calc(m); }

#include "fmi3_layer.c"

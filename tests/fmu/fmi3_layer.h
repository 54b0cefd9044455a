/* Types of the test FMI 3.0 layer (tests/fmu/fmi3_layer.c): a model's variable table. */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

typedef enum { T_F64, T_F32, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_I64, T_U64, T_BOOL } VType;

/* One variable: value reference, type, offset of its field in Model, number of elements (1: a scalar). */
typedef struct {
    unsigned vr;
    VType type;
    size_t offset;
    size_t n;
} VarDef;

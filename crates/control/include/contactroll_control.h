/* contactroll feeding-drive controller (paper Fig. 3): C ABI.
 * Same code as simulated by contactroll. Not a safety function.
 * SI units: m, m/s, N, N*s/m, s. No function panics or aborts; every output is finite.
 *
 * Kept in sync with the #[repr(C)] structs of crates/control (ffi.rs, params.rs, lib.rs):
 * tests/c/test_controller.c checks every offset and compares the sizes with
 * cr_drive_*_size(). */
#ifndef CONTACTROLL_CONTROL_H
#define CONTACTROLL_CONTROL_H
#include <stddef.h>
#include <stdint.h>

/* Return codes of the functions below. */
#define CR_OK 0
#define CR_ERR_NULL (-1)                /* a null pointer */
#define CR_ERR_STRUCT_SIZE (-2)         /* CrDriveParams.struct_size of no known version */
#define CR_ERR_NON_FINITE_ARGUMENT (-3) /* cr_drive_reset: NaN/inf argument (drive in error) */
/* A parameter outside its allowed range (the first one, in field order): */
#define CR_ERR_SAMPLE_TIME (-10)                /* (0, inf) s, 1/T finite */
#define CR_ERR_ENCODER_RESOLUTION (-11)         /* [0, inf) m */
#define CR_ERR_SPEED_FILTER_TIME_CONSTANT (-12) /* [0, inf) s */
#define CR_ERR_SUPPRESSION_TIME_CONSTANT (-13)  /* [0, inf) s */
#define CR_ERR_INTEGRAL_TIME (-14)              /* [0, inf) s, T/integral_time finite */
#define CR_ERR_FORCE_RAMP (-15)                 /* (0, inf] N/s */
#define CR_ERR_PEAK_FORCE (-16)                 /* (0, inf] N */
#define CR_ERR_CONTINUOUS_FORCE (-17)           /* (0, inf] N */
#define CR_ERR_THERMAL_TIME_CONSTANT (-18)      /* (0, inf] s */
#define CR_ERR_STANDSTILL_DERATING (-19)        /* (0, 1] */
#define CR_ERR_STANDSTILL_SPEED (-20)           /* [0, inf) m/s */
#define CR_ERR_VELOCITY_LIMIT (-21)             /* (0, inf] m/s */
#define CR_ERR_COMPUTATION_DELAY (-22)          /* {0, 1} */

/* Why the drive is in its error state: CrDriveOutputs.error_code, cr_drive_error_code().
 * The first cause since the last acknowledge (or reset) is kept. */
#define CR_REASON_NONE 0
#define CR_REASON_VELOCITY_LIMIT 1          /* |speed_act| > velocity_limit */
#define CR_REASON_NON_FINITE_POSITION 2     /* position NaN/inf */
#define CR_REASON_NON_FINITE_SET_POINT 3    /* force_set NaN/inf */
#define CR_REASON_INVALID_DAMPING_CONSTANT 4 /* damping_constant NaN, inf or < 0 */
#define CR_REASON_NON_FINITE_SPEED 5        /* speed overflowed (position jump ~1e308 m) */
#define CR_REASON_NON_FINITE_FORCE 6        /* demanded force overflowed, no force limit */

/* Versioned: struct_size = sizeof(CrDriveParams) of the caller's header, set by
 * cr_drive_params_default(). Parameters are only ever appended (each at a multiple of 8
 * bytes), so the library accepts the struct of any older header and gives the parameters it
 * lacks their ideal value; a size it does not know is refused with CR_ERR_STRUCT_SIZE.
 * The ranges are those of the CR_ERR_* codes above. */
typedef struct {
    uint32_t struct_size;              /* bytes, sizeof(CrDriveParams) */
    uint32_t reserved;                 /* 0 */
    double sample_time;                /* s, > 0 */
    double encoder_resolution;         /* m, 0 = ideal */
    double speed_filter_time_constant; /* s, 0 = ideal */
    double suppression_time_constant;  /* s, 0 = no suppression */
    double integral_time;              /* s, 0 = P only (anti-windup by clamping) */
    double force_ramp;                 /* N/s, INFINITY = step */
    double peak_force;                 /* N, INFINITY = ideal */
    double continuous_force;           /* N, INFINITY = ideal */
    double thermal_time_constant;      /* s, ideal 30 */
    double standstill_derating;        /* 1 = ideal */
    double standstill_speed;           /* m/s, ideal 0 */
    double velocity_limit;             /* m/s, INFINITY = off */
    uint8_t computation_delay;         /* 1 = one sample delay, 0 = ideal */
} CrDriveParams;

typedef struct {
    double position;         /* m, encoder x_act; NaN/inf trips the error state */
    double force_set;        /* N; NaN/inf trips the error state */
    double damping_constant; /* N*s/m, >= 0; otherwise trips the error state */
    uint8_t damping_enabled; /* 1 = speed controller (electronic damping) on */
} CrDriveInputs;

typedef struct {
    double force_command;    /* N, finite, within +-peak_force; 0 in the error state */
    double speed_act;        /* m/s */
    double diff_speed;       /* m/s */
    double damping_force;    /* N, before limiting */
    double force_set_ramped; /* N; held at 0 in the error state */
    uint8_t limited;         /* 1 = the demanded force exceeded the limit this sample */
    uint8_t in_force;        /* 1 = set point reached and not limited */
    uint8_t error;           /* 1 = error state: command 0 until cr_drive_acknowledge */
    uint8_t error_code;      /* CR_REASON_* */
} CrDriveOutputs;

/* Opaque; storage of cr_drive_controller_size() bytes, 8-aligned, owned by the caller. */
typedef struct CrDriveController CrDriveController;

size_t cr_drive_controller_size(void);
size_t cr_drive_params_size(void);  /* sizeof(CrDriveParams) of the library */
size_t cr_drive_inputs_size(void);  /* sizeof(CrDriveInputs) */
size_t cr_drive_outputs_size(void); /* sizeof(CrDriveOutputs) */

/* Fill the first struct_size bytes with the ideal parameters and set struct_size.
 * CR_OK, CR_ERR_NULL or CR_ERR_STRUCT_SIZE. */
int cr_drive_params_fill(CrDriveParams *params, size_t struct_size, double sample_time);
/* Ideal parameters (every non-ideal element off) of this header's version. */
static inline int cr_drive_params_default(CrDriveParams *params, double sample_time) {
    return cr_drive_params_fill(params, sizeof *params, sample_time);
}

/* CR_OK, CR_ERR_NULL, CR_ERR_STRUCT_SIZE or a parameter's CR_ERR_*; ctrl untouched on error. */
int cr_drive_init(CrDriveController *ctrl, const CrDriveParams *params);
/* At run time, keeping the state. Codes as cr_drive_init; the old parameters stay on error. */
int cr_drive_set_params(CrDriveController *ctrl, const CrDriveParams *params);
/* Steady state at position, speed, force (held within +-peak_force); leaves the error state.
 * CR_OK, CR_ERR_NULL, or CR_ERR_NON_FINITE_ARGUMENT (the drive is then in its error state). */
int cr_drive_reset(CrDriveController *ctrl, double position, double speed, double force);
/* One sample. CR_OK or CR_ERR_NULL. */
int cr_drive_step(CrDriveController *ctrl, const CrDriveInputs *in, CrDriveOutputs *out);
/* Leave the error state; the force ramps up from 0 at force_ramp. CR_OK or CR_ERR_NULL. */
int cr_drive_acknowledge(CrDriveController *ctrl);
/* CR_REASON_* of the error state, or CR_ERR_NULL. */
int cr_drive_error_code(const CrDriveController *ctrl);

#endif

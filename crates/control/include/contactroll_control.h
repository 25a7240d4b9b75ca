/* contactroll feeding-drive controller (paper Fig. 3): C ABI.
 * Same code as simulated by contactroll. Not a safety function.
 * SI units: m, m/s, N, N*s/m, s. */
#ifndef CONTACTROLL_CONTROL_H
#define CONTACTROLL_CONTROL_H
#include <stddef.h>
#include <stdint.h>

typedef struct {
    double sample_time;                /* s, > 0 */
    double encoder_resolution;         /* m, 0 = ideal */
    double speed_filter_time_constant; /* s, 0 = ideal */
    double suppression_time_constant;  /* s, 0 = no suppression */
    double integral_time;              /* s, 0 = P only */
    double force_ramp;                 /* N/s, INFINITY = step */
    double peak_force;                 /* N, INFINITY = ideal */
    double continuous_force;           /* N, INFINITY = ideal */
    double thermal_time_constant;      /* s */
    double standstill_derating;        /* 1 = ideal */
    double standstill_speed;           /* m/s */
    double velocity_limit;             /* m/s, INFINITY = off */
    uint8_t computation_delay;         /* 1 = one sample delay */
} CrDriveParams;

typedef struct {
    double position;         /* m, encoder x_act */
    double force_set;        /* N */
    double damping_constant; /* N*s/m */
    uint8_t damping_enabled;
} CrDriveInputs;

typedef struct {
    double force_command;    /* N */
    double speed_act;        /* m/s */
    double diff_speed;       /* m/s */
    double damping_force;    /* N */
    double force_set_ramped; /* N */
    uint8_t limited;
    uint8_t in_force;
    uint8_t error;
} CrDriveOutputs;

/* Opaque; storage of cr_drive_controller_size() bytes, 8-aligned, owned by the caller. */
typedef struct CrDriveController CrDriveController;

size_t cr_drive_controller_size(void);
int cr_drive_init(CrDriveController *ctrl, const CrDriveParams *params);
int cr_drive_reset(CrDriveController *ctrl, double position, double speed, double force);
int cr_drive_step(CrDriveController *ctrl, const CrDriveInputs *in, CrDriveOutputs *out);
int cr_drive_acknowledge(CrDriveController *ctrl);

#endif

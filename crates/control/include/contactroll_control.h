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
#define CR_ERR_COMMAND_REFUSED (-4)     /* cr_state_machine_command: not in this state */
#define CR_ERR_UNKNOWN_COMMAND (-5)     /* cr_state_machine_command: no such CR_CMD_* */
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

/* ---- The drive's state machine around the controller (docs/controller.md) ----------- */

/* A state-machine parameter outside its allowed range (the first one, in field order): */
#define CR_ERR_FORCE_RAMP_UP (-23)          /* (0, inf] N/s */
#define CR_ERR_FORCE_RAMP_DOWN (-24)        /* (0, inf] N/s */
#define CR_ERR_DAMPING_RAMP_UP (-25)        /* (0, inf] (N*s/m)/s */
#define CR_ERR_DAMPING_RAMP_DOWN (-26)      /* (0, inf] (N*s/m)/s */
#define CR_ERR_PARK_POSITION (-27)          /* [-1000, 1000] m */
#define CR_ERR_APPROACH_POSITION (-28)      /* [-1000, park_position) m */
#define CR_ERR_ROLL_CHANGE_POSITION (-29)   /* (approach_position, park_position] m */
#define CR_ERR_ROLL_CHANGE_DWELL (-30)      /* [0, inf) s */
#define CR_ERR_CONTACT_POSITION (-31)       /* [-inf, inf) m, -inf = off */
#define CR_ERR_CONTACT_FORCE (-32)          /* (0, inf] N, inf = off */
#define CR_ERR_APPROACH_SPEED (-33)         /* (0, 1000] m/s */
#define CR_ERR_MAX_SPEED (-34)              /* (0, 1000] m/s */
#define CR_ERR_MAX_ACCELERATION (-35)       /* [1e-6, 1e6] m/s^2 */
#define CR_ERR_MAX_JERK (-36)               /* [1e-6, 1e9] m/s^3 */
#define CR_ERR_POSITION_GAIN (-37)          /* [0, inf) N/m */
#define CR_ERR_VELOCITY_GAIN (-38)          /* [0, inf) N*s/m */
#define CR_ERR_FEEDFORWARD_MASS (-39)       /* [0, inf) kg */
#define CR_ERR_FOLLOWING_ERROR_LIMIT (-40)  /* (0, inf] m, inf = off */
#define CR_ERR_ENCODER_JUMP_LIMIT (-41)     /* (0, inf] m, inf = off */
#define CR_ERR_ENCODER_FROZEN_TIME (-42)    /* (0, inf] s, inf = off */
#define CR_ERR_FORCE_LIMIT_TIME (-43)       /* (0, inf] s, inf = off */
#define CR_ERR_BOUNCE_SPEED (-44)           /* (0, inf] m/s, inf = off */
#define CR_ERR_WATCHDOG_TIME (-45)          /* (0, inf] s, inf = off */

/* States: CrStateMachineOutputs.state, cr_state_machine_state(). */
#define CR_STATE_DISABLED 0    /* torque off */
#define CR_STATE_STANDSTILL 1  /* position loop holding */
#define CR_STATE_APPROACH 2    /* position loop on the approach profile, until contact */
#define CR_STATE_PRESSING 3    /* force control: nip force + electronic damping */
#define CR_STATE_RETRACT 4     /* position loop back to park */
#define CR_STATE_ROLL_CHANGE 5 /* to the roll-change position, dwell, then approach */
#define CR_STATE_FAULT 6       /* a fault's reaction, until acknowledged */

/* Commands: cr_state_machine_command(). */
#define CR_CMD_ENABLE 1      /* Disabled -> Standstill */
#define CR_CMD_DISABLE 2     /* any -> Disabled (a fault stays latched) */
#define CR_CMD_APPROACH 3    /* Standstill, Retract, RollChange -> Approach */
#define CR_CMD_RETRACT 4     /* Standstill, Approach, Pressing, RollChange -> Retract */
#define CR_CMD_ROLL_CHANGE 5 /* Standstill, Approach, Pressing, Retract -> RollChange */
#define CR_CMD_ACKNOWLEDGE 6 /* clear the fault; accepted in every state */

/* Faults (the first since the last acknowledge) and their reactions. */
#define CR_FAULT_NONE 0
#define CR_FAULT_ENCODER_JUMP 1       /* torque off */
#define CR_FAULT_ENCODER_FROZEN 2     /* torque off */
#define CR_FAULT_FOLLOWING_ERROR 3    /* torque off */
#define CR_FAULT_FORCE_AT_LIMIT 4     /* retract */
#define CR_FAULT_BOUNCING 5           /* hold force */
#define CR_FAULT_SET_POINT_WATCHDOG 6 /* hold force */
#define CR_FAULT_CONTROLLER 7         /* torque off; CR_REASON_* in drive.error_code */
#define CR_REACTION_NONE 0
#define CR_REACTION_HOLD_FORCE 1
#define CR_REACTION_RETRACT 2
#define CR_REACTION_TORQUE_OFF 3

/* Versioned as CrDriveParams; a missing tail takes the defaults of
 * cr_state_machine_params_default. Ranges: the CR_ERR_* codes above. */
typedef struct {
    uint32_t struct_size;         /* bytes, sizeof(CrStateMachineParams) */
    uint32_t reserved;            /* 0 */
    double force_ramp_up;         /* N/s, SetRampUp of the force set point */
    double force_ramp_down;       /* N/s, SetRampDown; also the fade of the force into a position mode */
    double damping_ramp_up;       /* (N*s/m)/s */
    double damping_ramp_down;     /* (N*s/m)/s */
    double park_position;         /* m, x_act where Retract ends */
    double approach_position;     /* m, end of the approach profile (beyond the contact) */
    double roll_change_position;  /* m, where a roll change waits */
    double roll_change_dwell;     /* s, wait there before approaching the new mill roll */
    double contact_position;      /* m, contact when x_act <= it; -INFINITY = off */
    double contact_force;         /* N, contact when the position loop pushes >= it; INFINITY = off */
    double approach_speed;        /* m/s, speed limit of the approach */
    double max_speed;             /* m/s, speed limit of retract and roll change */
    double max_acceleration;      /* m/s^2 */
    double max_jerk;              /* m/s^3 */
    double position_gain;         /* N/m */
    double velocity_gain;         /* N*s/m */
    double feedforward_mass;      /* kg, acceleration feed-forward */
    double following_error_limit; /* m */
    double encoder_jump_limit;    /* m per sample */
    double encoder_frozen_time;   /* s */
    double force_limit_time;      /* s */
    double bounce_speed;          /* m/s, diff_speed away from the mill roll */
    double watchdog_time;         /* s without set_point_alive */
} CrStateMachineParams;

typedef struct {
    CrDriveInputs drive;     /* position and the set-point targets (rate-limited here) */
    uint8_t set_point_alive; /* 1 = set points written or confirmed since the last sample */
} CrStateMachineInputs;

typedef struct {
    CrDriveOutputs drive;           /* force command and the controller's signals */
    double damping_constant_ramped; /* N*s/m in use */
    double position_ref;            /* m, the profile (in force control: x_act) */
    double speed_ref;               /* m/s */
    double following_error;         /* m, x_act - position_ref in the position modes */
    uint8_t state;                  /* CR_STATE_* */
    uint8_t fault;                  /* CR_FAULT_* */
    uint8_t reaction;               /* CR_REACTION_* */
} CrStateMachineOutputs;

/* Opaque; storage of cr_state_machine_size() bytes, 8-aligned, owned by the caller. */
typedef struct CrDriveStateMachine CrDriveStateMachine;

size_t cr_state_machine_size(void);
size_t cr_state_machine_params_size(void);
size_t cr_state_machine_inputs_size(void);
size_t cr_state_machine_outputs_size(void);

/* Fill with the defaults and set struct_size. CR_OK, CR_ERR_NULL or CR_ERR_STRUCT_SIZE. */
int cr_state_machine_params_fill(CrStateMachineParams *params, size_t struct_size);
static inline int cr_state_machine_params_default(CrStateMachineParams *params) {
    return cr_state_machine_params_fill(params, sizeof *params);
}
/* In Disabled. CR_OK, CR_ERR_NULL, CR_ERR_STRUCT_SIZE or a parameter's CR_ERR_* (-10 .. -45). */
int cr_state_machine_init(CrDriveStateMachine *sm, const CrDriveParams *drive,
                          const CrStateMachineParams *params);
int cr_state_machine_set_params(CrDriveStateMachine *sm, const CrDriveParams *drive,
                                const CrStateMachineParams *params);
/* Ramps at run time; CR_OK, CR_ERR_NULL or CR_ERR_FORCE_RAMP_UP .. CR_ERR_DAMPING_RAMP_DOWN. */
int cr_state_machine_set_ramps(CrDriveStateMachine *sm, double force_up, double force_down,
                               double damping_up, double damping_down);
/* Pressing in a steady state. CR_OK, CR_ERR_NULL or CR_ERR_NON_FINITE_ARGUMENT. */
int cr_state_machine_start_pressing(CrDriveStateMachine *sm, double position, double speed,
                                    double force, double damping_constant);
/* CR_CMD_*: CR_OK, CR_ERR_NULL, CR_ERR_UNKNOWN_COMMAND or CR_ERR_COMMAND_REFUSED. */
int cr_state_machine_command(CrDriveStateMachine *sm, int command);
/* One sample. CR_OK or CR_ERR_NULL. */
int cr_state_machine_step(CrDriveStateMachine *sm, const CrStateMachineInputs *in,
                          CrStateMachineOutputs *out);
int cr_state_machine_state(const CrDriveStateMachine *sm); /* CR_STATE_* or CR_ERR_NULL */
int cr_state_machine_fault(const CrDriveStateMachine *sm); /* CR_FAULT_* or CR_ERR_NULL */

#endif

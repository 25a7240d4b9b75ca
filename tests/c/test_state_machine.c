/* The drive's state machine through its C ABI: a transition (approach until contact, then
 * pressing), a fault (the set-point watchdog) and its acknowledge, a refused command, the
 * ramps at run time and the parameter codes. */
#include <math.h>
#include <stdalign.h>
#include <stddef.h>
#include <stdio.h>
#include "contactroll_control.h"

#define AT(type, field, offset) _Static_assert(offsetof(type, field) == (offset), #type "." #field)
AT(CrStateMachineParams, struct_size, 0); AT(CrStateMachineParams, params.force_ramp_up, 8);
AT(CrStateMachineParams, params.park_position, 40); AT(CrStateMachineParams, params.contact_force, 80);
AT(CrStateMachineParams, params.watchdog_time, 184);
AT(CrStateMachineInputs, drive, 0); AT(CrStateMachineInputs, set_point_alive, 32);
AT(CrStateMachineOutputs, drive, 0); AT(CrStateMachineOutputs, damping_constant_ramped, 48);
AT(CrStateMachineOutputs, position_ref, 56); AT(CrStateMachineOutputs, speed_ref, 64);
AT(CrStateMachineOutputs, following_error, 72); AT(CrStateMachineOutputs, state, 80);
AT(CrStateMachineOutputs, fault, 81); AT(CrStateMachineOutputs, reaction, 82);

static int failures = 0, checks = 0;
#define CHECK(cond, ...) do { checks++; if (!(cond)) { printf("FAIL: " __VA_ARGS__); printf("\n"); failures++; } } while (0)

static const double T = 125e-6;
static alignas(8) unsigned char storage[2048];

static CrStateMachineInputs at(double position, double force_set) {
    CrStateMachineInputs in = { .drive = { .position = position, .force_set = force_set,
                                           .damping_constant = 0.0, .damping_enabled = 1 },
                                .set_point_alive = 1 };
    return in;
}

static void sizes_match_the_library(void) {
    CHECK(sizeof(CrStateMachineParams) == cr_state_machine_params_size(), "params size");
    CHECK(sizeof(CrStateMachineInputs) == cr_state_machine_inputs_size(), "inputs size");
    CHECK(sizeof(CrStateMachineOutputs) == cr_state_machine_outputs_size(), "outputs size");
    CHECK(cr_state_machine_size() <= sizeof storage, "storage %zu", cr_state_machine_size());
}

static void approach_until_contact_then_pressing(void) {
    CrDriveParams d;
    CrStateMachineParams p;
    cr_drive_params_default(&d, T);
    CHECK(cr_state_machine_params_default(&p) == CR_OK && p.struct_size == sizeof p, "default");
    p.params.park_position = 0.02;
    p.params.approach_position = -0.005;
    p.params.roll_change_position = 0.01;
    p.params.contact_position = 0.0; /* contact from position: the rolls touch at x_act = 0 */
    p.params.contact_force = INFINITY;
    p.params.approach_speed = 0.05;
    p.params.force_ramp_up = 8000.0; /* 1 N per sample */
    CrDriveStateMachine *sm = (CrDriveStateMachine *)storage;
    CHECK(cr_state_machine_init(sm, &d, &p) == CR_OK, "init");
    CHECK(cr_state_machine_state(sm) == CR_STATE_DISABLED, "starts disabled");
    CHECK(cr_state_machine_command(sm, CR_CMD_APPROACH) == CR_ERR_COMMAND_REFUSED, "approach while disabled");
    CHECK(cr_state_machine_command(sm, 99) == CR_ERR_UNKNOWN_COMMAND, "unknown command");
    CHECK(cr_state_machine_command(sm, CR_CMD_ENABLE) == CR_OK, "enable");
    CrStateMachineOutputs out = {0};
    CrStateMachineInputs in = at(0.02, 2000.0);
    cr_state_machine_step(sm, &in, &out);
    CHECK(out.state == CR_STATE_STANDSTILL && out.position_ref == 0.02, "standstill at %g", out.position_ref);
    CHECK(cr_state_machine_command(sm, CR_CMD_APPROACH) == CR_OK, "approach");
    /* An ideal axis: the encoder reads the profile. */
    int k = 0;
    double x = 0.02;
    for (; k < 20000 && out.state != CR_STATE_PRESSING; k++) {
        in = at(x, 2000.0);
        cr_state_machine_step(sm, &in, &out);
        if (out.state == CR_STATE_APPROACH) x = out.position_ref;
    }
    CHECK(out.state == CR_STATE_PRESSING && x <= 1e-6 && x > -1e-4, "pressing at %g after %d samples", x, k);
    double f0 = out.drive.force_set_ramped;
    cr_state_machine_step(sm, &in, &out);
    CHECK(fabs(out.drive.force_set_ramped - (f0 + 1.0)) < 1e-9, "the set point ramps at 8 kN/s: %g",
          out.drive.force_set_ramped);
    CHECK(cr_state_machine_set_ramps(sm, 16000.0, 8000.0, INFINITY, INFINITY) == CR_OK, "set ramps");
    cr_state_machine_step(sm, &in, &out);
    CHECK(fabs(out.drive.force_set_ramped - (f0 + 3.0)) < 1e-9, "new rise rate: %g", out.drive.force_set_ramped);
    CHECK(cr_state_machine_set_ramps(sm, 0.0, 1.0, 1.0, 1.0) == CR_STATE_MACHINE_ERR_FORCE_RAMP_UP, "zero ramp refused");
}

static void watchdog_fault_holds_force_until_acknowledged(void) {
    CrDriveParams d;
    CrStateMachineParams p;
    cr_drive_params_default(&d, T);
    cr_state_machine_params_default(&p);
    p.params.watchdog_time = 0.01; /* 80 samples */
    CrDriveStateMachine *sm = (CrDriveStateMachine *)storage;
    CHECK(cr_state_machine_init(sm, &d, &p) == CR_OK, "init");
    CHECK(cr_state_machine_start_pressing(sm, 0.0, 0.0, 1500.0, 0.0) == CR_OK, "start pressing");
    CrStateMachineOutputs out = {0};
    CrStateMachineInputs in = at(0.0, 1500.0);
    in.set_point_alive = 0;
    int k = 0;
    for (; k < 200 && out.state != CR_STATE_FAULT; k++) cr_state_machine_step(sm, &in, &out);
    CHECK(k == 81 && out.fault == CR_FAULT_SET_POINT_WATCHDOG && out.reaction == CR_REACTION_HOLD_FORCE,
          "watchdog after %d samples: fault %d reaction %d", k, out.fault, out.reaction);
    CHECK(out.drive.force_command == 1500.0, "holds the force: %g", out.drive.force_command);
    CHECK(cr_state_machine_command(sm, CR_CMD_RETRACT) == CR_ERR_COMMAND_REFUSED, "blocked until acknowledged");
    CHECK(cr_state_machine_command(sm, CR_CMD_ACKNOWLEDGE) == CR_OK, "acknowledge");
    in.set_point_alive = 1;
    cr_state_machine_step(sm, &in, &out);
    CHECK(out.state == CR_STATE_PRESSING && out.fault == CR_FAULT_NONE && cr_state_machine_fault(sm) == 0,
          "pressing again: state %d fault %d", out.state, out.fault);
    CHECK(cr_state_machine_command(sm, CR_CMD_RETRACT) == CR_OK, "retract");
    cr_state_machine_step(sm, &in, &out);
    CHECK(out.state == CR_STATE_RETRACT, "retracting");
}

static void invalid_parameters_are_refused_with_their_code(void) {
    CrDriveParams d;
    CrStateMachineParams p;
    CrDriveStateMachine *sm = (CrDriveStateMachine *)storage;
    cr_drive_params_default(&d, T);
    cr_state_machine_params_default(&p);
    p.params.approach_position = p.params.park_position + 0.01;
    CHECK(cr_state_machine_init(sm, &d, &p) == CR_STATE_MACHINE_ERR_APPROACH_POSITION, "approach beyond park");
    cr_state_machine_params_default(&p);
    p.params.max_jerk = NAN;
    CHECK(cr_state_machine_init(sm, &d, &p) == CR_STATE_MACHINE_ERR_MAX_JERK, "NaN jerk");
    cr_state_machine_params_default(&p);
    d.params.sample_time = 0.0;
    CHECK(cr_state_machine_init(sm, &d, &p) == CR_ERR_SAMPLE_TIME, "drive parameter code");
    cr_drive_params_default(&d, T);
    p.struct_size = 12;
    CHECK(cr_state_machine_init(sm, &d, &p) == CR_ERR_STRUCT_SIZE, "unknown size");
    CHECK(cr_state_machine_init(sm, &d, NULL) == CR_ERR_NULL, "null");
    CHECK(cr_state_machine_step(NULL, NULL, NULL) == CR_ERR_NULL, "null step");
}

int main(void) {
    sizes_match_the_library();
    approach_until_contact_then_pressing();
    watchdog_fault_holds_force_until_acknowledged();
    invalid_parameters_are_refused_with_their_code();
    printf("%d passed, %d failed\n", checks - failures, failures);
    return failures ? 1 : 0;
}

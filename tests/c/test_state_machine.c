/* The drive's state machine through its C ABI: a transition (approach until contact, then
 * pressing), a fault (the set-point watchdog) and its acknowledge, a refused command, the
 * ramps at run time and the parameter codes; then the Rust state machine's trace replayed
 * bit for bit (crates/control-ffi/tests/trace.rs writes it). */
#include <math.h>
#include <stdalign.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include "contactroll_control.h"
#include "trace_reader.h"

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

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* What a replay of the trace found. */
typedef struct {
    int ok, samples, mismatches, first_mismatch, commands, command_mismatches;
    unsigned states_seen, faults_seen; /* bit n: state / fault n occurred */
} Replay;

/* Replay the trace through the C ABI: the parameters, then per line a command (its code and
 * the answer Rust got) or a sample (the inputs and every output Rust gave, doubles as the hex
 * of their bits). `perturb` >= 0: that sample's encoder reading moved by one count (1 um),
 * to show the comparison catches a difference. */
static Replay replay(const char *path, int perturb) {
    Replay r = { .first_mismatch = -1 };
    FILE *f = fopen(path, "r");
    if (!f) return r;
    CrDriveParams d;
    CrStateMachineParams p;
    cr_drive_params_default(&d, T);
    cr_state_machine_params_default(&p);
    CrStateMachineParamValues *m = &p.params;
    double *machine[] = { &m->force_ramp_up, &m->force_ramp_down, &m->damping_ramp_up,
                          &m->damping_ramp_down, &m->park_position, &m->approach_position,
                          &m->roll_change_position, &m->roll_change_dwell, &m->contact_position,
                          &m->contact_force, &m->approach_speed, &m->max_speed,
                          &m->max_acceleration, &m->max_jerk, &m->position_gain,
                          &m->velocity_gain, &m->feedforward_mass, &m->following_error_limit,
                          &m->encoder_jump_limit, &m->encoder_frozen_time, &m->force_limit_time,
                          &m->bounce_speed, &m->watchdog_time };
    char word[32];
    int ok = read_drive_params(f, &d);
    ok = ok && fscanf(f, "%31s", word) == 1 && strcmp(word, "machine") == 0;
    for (size_t i = 0; ok && i < sizeof machine / sizeof machine[0]; i++) ok = read_double(f, machine[i]);
    CrDriveStateMachine *sm = (CrDriveStateMachine *)storage;
    ok = ok && cr_state_machine_init(sm, &d, &p) == CR_OK;
    while (ok && fscanf(f, "%31s", word) == 1) {
        if (strcmp(word, "command") == 0) {
            int code, want;
            ok = fscanf(f, "%d %d", &code, &want) == 2;
            r.command_mismatches += ok && cr_state_machine_command(sm, code) != want;
            r.commands++;
            continue;
        }
        ok = strcmp(word, "step") == 0;
        CrStateMachineInputs in;
        CrStateMachineOutputs want;
        unsigned en, alive, lim, inf, err, code, state, fault, reaction;
        ok = ok && read_double(f, &in.drive.position) && read_double(f, &in.drive.force_set)
             && read_double(f, &in.drive.damping_constant) && fscanf(f, "%u %u", &en, &alive) == 2
             && read_double(f, &want.drive.force_command) && read_double(f, &want.drive.speed_act)
             && read_double(f, &want.drive.diff_speed) && read_double(f, &want.drive.damping_force)
             && read_double(f, &want.drive.force_set_ramped)
             && fscanf(f, "%u %u %u %u", &lim, &inf, &err, &code) == 4
             && read_double(f, &want.damping_constant_ramped) && read_double(f, &want.position_ref)
             && read_double(f, &want.speed_ref) && read_double(f, &want.following_error)
             && fscanf(f, "%u %u %u", &state, &fault, &reaction) == 3;
        if (!ok) break;
        in.drive.damping_enabled = (uint8_t)en;
        in.set_point_alive = (uint8_t)alive;
        if (r.samples == perturb) in.drive.position += 1e-6;
        CrStateMachineOutputs out;
        cr_state_machine_step(sm, &in, &out);
        const CrDriveOutputs *o = &out.drive;
        int same = same_bits(o->force_command, want.drive.force_command)
                   && same_bits(o->speed_act, want.drive.speed_act)
                   && same_bits(o->diff_speed, want.drive.diff_speed)
                   && same_bits(o->damping_force, want.drive.damping_force)
                   && same_bits(o->force_set_ramped, want.drive.force_set_ramped)
                   && o->limited == lim && o->in_force == inf && o->error == err
                   && o->error_code == code
                   && same_bits(out.damping_constant_ramped, want.damping_constant_ramped)
                   && same_bits(out.position_ref, want.position_ref)
                   && same_bits(out.speed_ref, want.speed_ref)
                   && same_bits(out.following_error, want.following_error)
                   && out.state == state && out.fault == fault && out.reaction == reaction;
        if (!same && r.mismatches++ == 0) r.first_mismatch = r.samples;
        if (!same && r.mismatches <= 3 && perturb < 0)
            printf("sample %d: force %.17g (Rust %.17g), state %u (Rust %u)\n", r.samples,
                   o->force_command, want.drive.force_command, out.state, state);
        r.states_seen |= 1u << (out.state & 31);
        r.faults_seen |= 1u << (out.fault & 31);
        r.samples++;
    }
    fclose(f);
    r.ok = ok;
    return r;
}

static void replays_the_rust_trace_bit_for_bit(const char *path) {
    Replay r = replay(path, -1);
    CHECK(r.samples > 0, "no reference trace %s (cargo test -p contactroll-control-ffi --test trace)",
          path);
    if (r.samples == 0) return;
    CHECK(r.ok, "trace unreadable after %d samples", r.samples);
    CHECK(r.mismatches == 0, "%d of %d samples differ from Rust (first %d)", r.mismatches,
          r.samples, r.first_mismatch);
    CHECK(r.command_mismatches == 0 && r.commands >= 5, "%d of %d commands answered otherwise",
          r.command_mismatches, r.commands);
    unsigned states = 1u << CR_STATE_STANDSTILL | 1u << CR_STATE_APPROACH | 1u << CR_STATE_PRESSING
                      | 1u << CR_STATE_FAULT | 1u << CR_STATE_RETRACT;
    unsigned faults = 1u << CR_FAULT_SET_POINT_WATCHDOG | 1u << CR_FAULT_FORCE_AT_LIMIT;
    CHECK((r.states_seen & states) == states && (r.faults_seen & faults) == faults,
          "trace covers states %#x, faults %#x", r.states_seen, r.faults_seen);
    /* The comparison can fail: one encoder count more at one sample in pressing. */
    int k = r.samples / 3;
    Replay bad = replay(path, k);
    CHECK(bad.mismatches > 0 && bad.first_mismatch == k, "a perturbed sample %d went unnoticed", k);
    printf("state machine trace: %d samples, %d commands, bit for bit; one count more at sample "
           "%d: %d samples differ\n", r.samples, r.commands, k, bad.mismatches);
}

int main(int argc, char **argv) {
    sizes_match_the_library();
    approach_until_contact_then_pressing();
    watchdog_fault_holds_force_until_acknowledged();
    invalid_parameters_are_refused_with_their_code();
    replays_the_rust_trace_bit_for_bit(argc > 1 ? argv[1] : "target/state_machine_trace.txt");
    printf("%d passed, %d failed\n", checks - failures, failures);
    return failures ? 1 : 0;
}

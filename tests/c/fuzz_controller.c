/* Fuzz of the C ABI: thousands of random parameter sets and inputs, NaN, +-inf, negatives, 0,
 * subnormals and 1e300 included, through init / reset / step / acknowledge / set_params, and
 * through the state machine (init / start_pressing / command / step / set_ramps) with random
 * commands: outputs finite, within the peak force, 0 with the torque off, codes documented.
 * Asserts: no crash or abort, init accepts or returns a documented code, every output finite,
 * |force command| within the peak force in force, 0 in the error state, and the error state
 * entered on every non-finite (or negative damping) input. Seeded: failures reproduce. */
#include <math.h>
#include <stdalign.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "contactroll_control.h"

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint64_t next(void) { /* xorshift64* */
    rng ^= rng >> 12; rng ^= rng << 25; rng ^= rng >> 27;
    return rng * 2685821657736338717ull;
}
static double uniform(void) { return (double)(next() >> 11) * 0x1.0p-53; }
static int chance(double p) { return uniform() < p; }

/* A value for a parameter or input: mostly plausible (log-uniform 1e-6 .. 1e4 around a
 * typical value), often pathological. */
static double value(double typical) {
    static const double special[] = { NAN, INFINITY, -INFINITY, -1.0, 0.0, 1e300, -1e300,
                                      4.9e-324, 1e-310, 1.0, -0.0, 1.7e308 };
    if (chance(0.15)) return special[next() % (sizeof special / sizeof special[0])];
    return typical * pow(10.0, 6.0 * uniform() - 3.0);
}

static void random_params(CrDriveParams *p) {
    cr_drive_params_default(p, chance(0.9) ? 125e-6 * pow(10.0, 2.0 * uniform() - 1.0) : value(1e-4));
    if (chance(0.3)) p->params.encoder_resolution = value(1e-6);
    if (chance(0.3)) p->params.speed_filter_time_constant = value(1e-3);
    if (chance(0.3)) p->params.suppression_time_constant = value(1.0);
    if (chance(0.3)) p->params.integral_time = value(0.01);
    if (chance(0.5)) p->params.force_ramp = value(1e4);
    if (chance(0.6)) p->params.peak_force = value(2000.0);
    if (chance(0.4)) p->params.continuous_force = value(1000.0);
    if (chance(0.3)) p->params.thermal_time_constant = value(0.1);
    if (chance(0.3)) p->params.standstill_derating = chance(0.5) ? uniform() : value(0.5);
    if (chance(0.3)) p->params.standstill_speed = value(0.01);
    if (chance(0.3)) p->params.velocity_limit = value(0.5);
    if (chance(0.3)) p->params.computation_delay = chance(0.8) ? 1 : (uint8_t)next();
    if (chance(0.05)) p->struct_size = (uint32_t)(next() % 256);
}

/* The peak force the library uses: ideal (inf) when an older (smaller) struct lacks it. */
static double peak_in_force(const CrDriveParams *p) {
    return p->struct_size >= offsetof(CrDriveParams, params.peak_force) + sizeof p->params.peak_force
               ? p->params.peak_force : INFINITY;
}

static int documented(int rc) { return rc == CR_OK || rc == CR_ERR_STRUCT_SIZE || (rc <= -10 && rc >= -22); }

static int failures = 0;
#define CHECK(cond, ...) do { if (!(cond)) { if (failures++ < 20) { printf("FAIL (case %d, sample %d): ", n, k); printf(__VA_ARGS__); printf("\n"); } } } while (0)

static void random_state_machine_params(CrStateMachineParams *p) {
    cr_state_machine_params_default(p);
    double *field = &p->params.force_ramp_up;
    const int n = (int)((sizeof *p - offsetof(CrStateMachineParams, params)) / sizeof(double));
    for (int i = 0; i < n; i++)
        if (chance(0.15)) field[i] = value(field[i] != 0.0 && isfinite(field[i]) ? fabs(field[i]) : 1.0);
    if (chance(0.02)) p->struct_size = (uint32_t)(next() % 256);
}

static int sm_documented(int rc) { return rc == CR_OK || rc == CR_ERR_STRUCT_SIZE || (rc <= -10 && rc >= -45); }

/* The state machine under random parameters, commands and inputs. */
static int fuzz_state_machine(void) {
    static alignas(8) unsigned char storage[2048];
    CrDriveStateMachine *sm = (CrDriveStateMachine *)storage;
    int failures = 0, accepted = 0, samples = 0, n = 0, k = -1;
    (void)k;
#undef CHECK
#define CHECK(cond, ...) do { if (!(cond)) { if (failures++ < 20) { printf("FAIL (state machine case %d, sample %d): ", n, k); printf(__VA_ARGS__); printf("\n"); } } } while (0)
    for (n = 0; n < 3000; n++, k = -1) {
        CrDriveParams d;
        CrStateMachineParams p;
        random_params(&d);
        random_state_machine_params(&p);
        int rc = cr_state_machine_init(sm, &d, &p);
        CHECK(sm_documented(rc), "init returned %d", rc);
        if (rc != CR_OK) continue;
        accepted++;
        double peak = peak_in_force(&d);
        if (chance(0.5)) cr_state_machine_start_pressing(sm, value(0.01), value(1e-3), value(1000.0), value(1e4));
        else cr_state_machine_command(sm, CR_CMD_ENABLE);
        double x = 0.0, force_set = value(1000.0), b = value(1e4);
        for (k = 0; k < 400; k++) {
            if (chance(0.02)) {
                rc = cr_state_machine_command(sm, (int)(next() % 8));
                CHECK(rc == CR_OK || rc == CR_ERR_COMMAND_REFUSED || rc == CR_ERR_UNKNOWN_COMMAND, "command %d", rc);
            }
            if (chance(0.005)) {
                rc = cr_state_machine_set_ramps(sm, value(1e4), value(1e4), value(1e6), value(1e6));
                CHECK(rc == CR_OK || (rc <= -23 && rc >= -26), "set_ramps %d", rc);
            }
            x += chance(0.05) ? value(1e-3) : 1e-4 * (uniform() - 0.5);
            if (chance(0.02)) force_set = value(1000.0);
            if (chance(0.02)) b = value(1e4);
            CrStateMachineInputs in = { .drive = { .position = chance(0.01) ? value(1.0) : x,
                                                   .force_set = force_set, .damping_constant = b,
                                                   .damping_enabled = chance(0.95) },
                                        .set_point_alive = chance(0.99) };
            CrStateMachineOutputs out;
            CHECK(cr_state_machine_step(sm, &in, &out) == CR_OK, "step");
            samples++;
            CHECK(isfinite(out.drive.force_command) && isfinite(out.drive.speed_act)
                  && isfinite(out.drive.force_set_ramped) && isfinite(out.damping_constant_ramped)
                  && isfinite(out.position_ref) && isfinite(out.speed_ref) && isfinite(out.following_error),
                  "non-finite output in state %d", out.state);
            CHECK(fabs(out.drive.force_command) <= peak, "force %g beyond peak %g", out.drive.force_command, peak);
            CHECK(out.state <= CR_STATE_FAULT && out.fault <= CR_FAULT_CONTROLLER
                  && out.reaction <= CR_REACTION_TORQUE_OFF, "codes %d %d %d", out.state, out.fault, out.reaction);
            CHECK((out.state == CR_STATE_FAULT) == (out.fault != CR_FAULT_NONE) || out.state == CR_STATE_DISABLED,
                  "state %d with fault %d", out.state, out.fault);
            if (out.state == CR_STATE_DISABLED || out.reaction == CR_REACTION_TORQUE_OFF)
                CHECK(out.drive.force_command == 0.0, "torque off but force %g", out.drive.force_command);
            CHECK(cr_state_machine_state(sm) == out.state, "getter disagrees");
        }
    }
    printf("fuzz: 3000 state-machine parameter sets (%d accepted), %d samples, %d failures\n", accepted,
           samples, failures);
    return failures;
}

int main(void) {
    static alignas(8) unsigned char storage[1024];
    CrDriveController *c = (CrDriveController *)storage;
    int accepted = 0, refused = 0, samples = 0, trips = 0;
    const int cases = 5000;
    for (int n = 0, k = -1; n < cases; n++, k = -1) {
        CrDriveParams p;
        random_params(&p);
        int rc = cr_drive_init(c, &p);
        CHECK(documented(rc), "init returned %d", rc);
        if (rc != CR_OK) { refused++; continue; }
        accepted++;
        double peak = peak_in_force(&p);
        double x = 0.0;
        if (chance(0.5)) {
            rc = cr_drive_reset(c, value(0.01), value(1e-3), value(1000.0));
            CHECK(rc == CR_OK || rc == CR_ERR_NON_FINITE_ARGUMENT, "reset returned %d", rc);
        }
        double force_set = value(1000.0), b = value(1e4);
        for (k = 0; k < 300; k++) {
            x += chance(0.05) ? value(1e-3) : 1e-4 * (uniform() - 0.5);
            if (chance(0.02)) force_set = value(1000.0);
            if (chance(0.02)) b = value(1e4);
            CrDriveInputs in = { .position = chance(0.01) ? value(1.0) : x, .force_set = force_set,
                                 .damping_constant = b, .damping_enabled = chance(0.95) };
            CrDriveOutputs out;
            CHECK(cr_drive_step(c, &in, &out) == CR_OK, "step");
            samples++;
            CHECK(isfinite(out.force_command) && isfinite(out.speed_act) && isfinite(out.diff_speed)
                  && isfinite(out.damping_force) && isfinite(out.force_set_ramped),
                  "non-finite output: F %g v %g dv %g Fd %g Fs %g", out.force_command, out.speed_act,
                  out.diff_speed, out.damping_force, out.force_set_ramped);
            CHECK(fabs(out.force_command) <= peak, "force %g beyond peak %g", out.force_command, peak);
            int bad_input = !isfinite(in.position) || !isfinite(in.force_set)
                            || !(in.damping_constant >= 0.0 && isfinite(in.damping_constant));
            if (bad_input) CHECK(out.error == 1 && out.error_code != CR_REASON_NONE,
                                 "non-finite input without error state (x %g F %g B %g)",
                                 in.position, in.force_set, in.damping_constant);
            if (out.error) {
                trips++;
                CHECK(out.force_command == 0.0, "force %g in error state", out.force_command);
                CHECK(out.error_code != CR_REASON_NONE && out.error_code <= CR_REASON_NON_FINITE_FORCE,
                      "error code %d", out.error_code);
                CHECK(cr_drive_error_code(c) == out.error_code, "getter disagrees");
            } else {
                CHECK(out.error_code == CR_REASON_NONE, "error code %d without error", out.error_code);
            }
            if (chance(0.03)) cr_drive_acknowledge(c);
            if (chance(0.005)) {
                CrDriveParams q;
                random_params(&q);
                rc = cr_drive_set_params(c, &q);
                CHECK(documented(rc), "set_params returned %d", rc);
                if (rc == CR_OK) peak = peak_in_force(&q);
            }
        }
    }
    printf("fuzz: %d parameter sets (%d accepted, %d refused), %d samples, %d in error state, %d failures\n",
           cases, accepted, refused, samples, trips, failures);
    failures += fuzz_state_machine();
    return failures ? 1 : 0;
}

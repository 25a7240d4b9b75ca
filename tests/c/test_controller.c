/* The controller through its C ABI, as a drive or another tool would call it. */
#include <math.h>
#include <stdalign.h>
#include <stdio.h>
#include <stdlib.h>
#include "contactroll_control.h"

static int failures = 0, checks = 0;
#define CHECK(cond, ...) do { checks++; if (!(cond)) { printf("FAIL: " __VA_ARGS__); printf("\n"); failures++; } } while (0)

int main(void) {
    const double T = 125e-6;
    CrDriveParams p = {
        .sample_time = T, .encoder_resolution = 0.0, .speed_filter_time_constant = 0.0,
        .suppression_time_constant = 0.0, .integral_time = 0.0, .force_ramp = INFINITY,
        .peak_force = 4000.0, .continuous_force = INFINITY, .thermal_time_constant = 30.0,
        .standstill_derating = 1.0, .standstill_speed = 0.0, .velocity_limit = INFINITY,
        .computation_delay = 0,
    };
    /* Caller-owned storage, no allocation inside. */
    static alignas(8) unsigned char storage[1024];
    CHECK(cr_drive_controller_size() <= sizeof storage, "storage too small: %zu", cr_drive_controller_size());
    CrDriveController *c = (CrDriveController *)storage;
    CHECK(cr_drive_init(c, &p) == 0, "init");
    CHECK(cr_drive_reset(c, 0.0, 0.0, 0.0) == 0, "reset");

    /* Moving away from the mill roll at 0.02 m/s: F = Force_set + B_L * v (paper eq. {1}). */
    CrDriveOutputs out;
    for (int k = 1; k <= 10; k++) {
        CrDriveInputs in = { .position = 0.02 * k * T, .force_set = 3000.0,
                             .damping_constant = 5000.0, .damping_enabled = 1 };
        CHECK(cr_drive_step(c, &in, &out) == 0, "step");
    }
    CHECK(fabs(out.speed_act - 0.02) < 1e-12, "speed %g", out.speed_act);
    CHECK(fabs(out.force_command - 3100.0) < 1e-9, "force %g", out.force_command);
    CHECK(out.limited == 0 && out.in_force == 1, "flags");

    /* Above the peak force the command is clamped and the limit reported. */
    CrDriveInputs fast = { .position = 0.02 * 10 * T + 1.0 * T, .force_set = 3000.0,
                           .damping_constant = 5000.0, .damping_enabled = 1 };
    cr_drive_step(c, &fast, &out);
    CHECK(out.force_command == 4000.0 && out.limited == 1, "limit %g", out.force_command);

    /* Bad arguments are refused. */
    CrDriveParams bad = p;
    bad.sample_time = 0.0;
    CHECK(cr_drive_init(c, &bad) == -1, "zero sample time accepted");
    CHECK(cr_drive_step(NULL, &fast, &out) == -1, "null accepted");

    printf("%d passed, %d failed\n", checks - failures, failures);
    return failures ? 1 : 0;
}

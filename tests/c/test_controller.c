/* The controller through its C ABI, as a drive or another tool would call it. */
#include <math.h>
#include <stdalign.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "contactroll_control.h"

/* The header's layout, pinned at compile time; crates/control/src/tests.rs pins the same
 * offsets on the Rust side (c_abi_layout_matches_the_header), so the two cannot drift. */
#define AT(type, field, offset) _Static_assert(offsetof(type, field) == (offset), #type "." #field)
AT(CrDriveParams, struct_size, 0); AT(CrDriveParams, reserved, 4);
AT(CrDriveParams, sample_time, 8); AT(CrDriveParams, encoder_resolution, 16);
AT(CrDriveParams, speed_filter_time_constant, 24); AT(CrDriveParams, suppression_time_constant, 32);
AT(CrDriveParams, integral_time, 40); AT(CrDriveParams, force_ramp, 48);
AT(CrDriveParams, peak_force, 56); AT(CrDriveParams, continuous_force, 64);
AT(CrDriveParams, thermal_time_constant, 72); AT(CrDriveParams, standstill_derating, 80);
AT(CrDriveParams, standstill_speed, 88); AT(CrDriveParams, velocity_limit, 96);
AT(CrDriveParams, computation_delay, 104);
AT(CrDriveInputs, position, 0); AT(CrDriveInputs, force_set, 8);
AT(CrDriveInputs, damping_constant, 16); AT(CrDriveInputs, damping_enabled, 24);
AT(CrDriveOutputs, force_command, 0); AT(CrDriveOutputs, speed_act, 8);
AT(CrDriveOutputs, diff_speed, 16); AT(CrDriveOutputs, damping_force, 24);
AT(CrDriveOutputs, force_set_ramped, 32); AT(CrDriveOutputs, limited, 40);
AT(CrDriveOutputs, in_force, 41); AT(CrDriveOutputs, error, 42); AT(CrDriveOutputs, error_code, 43);

static int failures = 0, checks = 0;
#define CHECK(cond, ...) do { checks++; if (!(cond)) { printf("FAIL: " __VA_ARGS__); printf("\n"); failures++; } } while (0)

static const double T = 125e-6;
static alignas(8) unsigned char storage[1024];

static CrDriveInputs at(double position, double force_set, double b) {
    CrDriveInputs in = { .position = position, .force_set = force_set, .damping_constant = b,
                         .damping_enabled = 1 };
    return in;
}

static void sizes_match_the_library(void) {
    CHECK(sizeof(CrDriveParams) == cr_drive_params_size(), "params %zu vs %zu",
          sizeof(CrDriveParams), cr_drive_params_size());
    CHECK(sizeof(CrDriveInputs) == cr_drive_inputs_size(), "inputs %zu vs %zu",
          sizeof(CrDriveInputs), cr_drive_inputs_size());
    CHECK(sizeof(CrDriveOutputs) == cr_drive_outputs_size(), "outputs %zu vs %zu",
          sizeof(CrDriveOutputs), cr_drive_outputs_size());
    CHECK(cr_drive_controller_size() <= sizeof storage, "storage too small: %zu",
          cr_drive_controller_size());
}

static void damping_force_and_peak_limit(void) {
    CrDriveParams p;
    CHECK(cr_drive_params_default(&p, T) == CR_OK, "default");
    CHECK(p.struct_size == sizeof p && p.force_ramp == INFINITY && p.thermal_time_constant == 30.0
          && p.standstill_derating == 1.0 && p.computation_delay == 0, "ideal defaults");
    p.peak_force = 4000.0;
    CrDriveController *c = (CrDriveController *)storage;
    CHECK(cr_drive_init(c, &p) == CR_OK, "init");
    CHECK(cr_drive_reset(c, 0.0, 0.0, 0.0) == CR_OK, "reset");

    /* Moving away from the mill roll at 0.02 m/s: F = Force_set + B_L * v (paper eq. {1}). */
    CrDriveOutputs out;
    for (int k = 1; k <= 10; k++) {
        CrDriveInputs in = at(0.02 * k * T, 3000.0, 5000.0);
        CHECK(cr_drive_step(c, &in, &out) == CR_OK, "step");
    }
    CHECK(fabs(out.speed_act - 0.02) < 1e-12, "speed %g", out.speed_act);
    CHECK(fabs(out.force_command - 3100.0) < 1e-9, "force %g", out.force_command);
    CHECK(out.limited == 0 && out.in_force == 1, "flags");

    /* Above the peak force the command is clamped and the limit reported. */
    CrDriveInputs fast = at(0.02 * 10 * T + 1.0 * T, 3000.0, 5000.0);
    cr_drive_step(c, &fast, &out);
    CHECK(out.force_command == 4000.0 && out.limited == 1 && out.in_force == 0, "limit %g",
          out.force_command);
    CHECK(cr_drive_step(NULL, &fast, &out) == CR_ERR_NULL, "null accepted");
}

static void invalid_parameters_are_refused_with_their_code(void) {
    CrDriveController *c = (CrDriveController *)storage;
    CrDriveParams p;
    cr_drive_params_default(&p, 0.0);
    CHECK(cr_drive_init(c, &p) == CR_ERR_SAMPLE_TIME, "zero sample time");
    cr_drive_params_default(&p, T);
    p.force_ramp = -1.0;
    CHECK(cr_drive_init(c, &p) == CR_ERR_FORCE_RAMP, "negative force ramp");
    cr_drive_params_default(&p, T);
    p.peak_force = NAN;
    CHECK(cr_drive_init(c, &p) == CR_ERR_PEAK_FORCE, "NaN peak force");
    cr_drive_params_default(&p, T);
    p.standstill_derating = 1.5;
    CHECK(cr_drive_init(c, &p) == CR_ERR_STANDSTILL_DERATING, "derating 1.5");
    cr_drive_params_default(&p, T);
    p.computation_delay = 2;
    CHECK(cr_drive_init(c, &p) == CR_ERR_COMPUTATION_DELAY, "delay 2");
    CHECK(cr_drive_init(c, NULL) == CR_ERR_NULL, "null params");

    /* At run time: refused, the old parameters stay in force. */
    cr_drive_params_default(&p, T);
    p.peak_force = 1000.0;
    CHECK(cr_drive_init(c, &p) == CR_OK, "init");
    cr_drive_reset(c, 0.0, 0.0, 0.0);
    CrDriveParams bad = p;
    bad.peak_force = -5.0;
    CHECK(cr_drive_set_params(c, &bad) == CR_ERR_PEAK_FORCE, "set_params negative peak");
    CrDriveOutputs out;
    CrDriveInputs in = at(0.0, 1500.0, 0.0);
    cr_drive_step(c, &in, &out);
    CHECK(out.force_command == 1000.0 && out.limited == 1, "old peak kept: %g", out.force_command);
}

static void params_struct_versions(void) {
    CrDriveController *c = (CrDriveController *)storage;
    CrDriveParams p;
    /* An older header's struct ends before computation_delay: the byte after it is not read
     * and the missing parameter is ideal (no delay). */
    cr_drive_params_default(&p, T);
    p.computation_delay = 1;
    p.struct_size = offsetof(CrDriveParams, computation_delay);
    CHECK(cr_drive_init(c, &p) == CR_OK, "older (smaller) struct refused");
    cr_drive_reset(c, 0.0, 0.0, 100.0);
    CrDriveOutputs out;
    CrDriveInputs in = at(0.0, 200.0, 0.0);
    cr_drive_step(c, &in, &out);
    CHECK(out.force_command == 200.0, "missing computation_delay not ideal: %g", out.force_command);
    /* Sizes of no version. */
    const uint32_t unknown[] = { 0, 8, 12, 20, (uint32_t)sizeof p + 8, 4096 };
    for (size_t i = 0; i < sizeof unknown / sizeof unknown[0]; i++) {
        p.struct_size = unknown[i];
        CHECK(cr_drive_init(c, &p) == CR_ERR_STRUCT_SIZE, "struct_size %u accepted", unknown[i]);
        CHECK(cr_drive_set_params(c, &p) == CR_ERR_STRUCT_SIZE, "set_params size %u", unknown[i]);
    }
    CHECK(cr_drive_params_fill(&p, sizeof p + 8, T) == CR_ERR_STRUCT_SIZE, "fill larger");
    /* Filling an older struct writes only its bytes. */
    unsigned char buf[sizeof(CrDriveParams)];
    memset(buf, 0xAB, sizeof buf);
    size_t older = offsetof(CrDriveParams, computation_delay);
    CHECK(cr_drive_params_fill((CrDriveParams *)buf, older, T) == CR_OK, "fill older");
    CHECK(buf[older] == 0xAB, "fill wrote past the caller's struct");
}

static void non_finite_inputs_trip_with_reason(void) {
    CrDriveController *c = (CrDriveController *)storage;
    CrDriveParams p;
    cr_drive_params_default(&p, T);
    p.force_ramp = 1e4; /* 1.25 N per sample */
    cr_drive_init(c, &p);
    cr_drive_reset(c, 0.0, 0.0, 1500.0);
    CrDriveOutputs out;
    CrDriveInputs in = at(NAN, 1500.0, 1000.0);
    cr_drive_step(c, &in, &out);
    CHECK(out.error == 1 && out.error_code == CR_REASON_NON_FINITE_POSITION
          && out.force_command == 0.0, "NaN position: error %d code %d force %g", out.error,
          out.error_code, out.force_command);
    CHECK(cr_drive_error_code(c) == CR_REASON_NON_FINITE_POSITION, "getter");
    in = at(0.0, INFINITY, 1000.0);
    cr_drive_step(c, &in, &out);
    CHECK(out.error_code == CR_REASON_NON_FINITE_POSITION, "the first reason is kept");
    in = at(0.0, 1500.0, 1000.0);
    for (int k = 0; k < 100; k++) cr_drive_step(c, &in, &out);
    CHECK(out.force_command == 0.0 && out.force_set_ramped == 0.0, "error holds the output at 0");
    /* Acknowledge: the force ramps up from 0. */
    cr_drive_acknowledge(c);
    cr_drive_step(c, &in, &out);
    CHECK(out.error == 0 && out.error_code == CR_REASON_NONE && fabs(out.force_command - 1.25) < 1e-9,
          "after acknowledge %g", out.force_command);
    in = at(0.0, NAN, 0.0);
    cr_drive_step(c, &in, &out);
    CHECK(out.error_code == CR_REASON_NON_FINITE_SET_POINT, "NaN set point: %d", out.error_code);
    cr_drive_acknowledge(c);
    in = at(0.0, 0.0, -1.0);
    cr_drive_step(c, &in, &out);
    CHECK(out.error_code == CR_REASON_INVALID_DAMPING_CONSTANT, "negative B_L: %d", out.error_code);
    CHECK(cr_drive_reset(c, NAN, 0.0, 0.0) == CR_ERR_NON_FINITE_ARGUMENT
          && cr_drive_error_code(c) == CR_REASON_NON_FINITE_POSITION, "reset with NaN");
}

int main(void) {
    sizes_match_the_library();
    damping_force_and_peak_limit();
    invalid_parameters_are_refused_with_their_code();
    params_struct_versions();
    non_finite_inputs_trip_with_reason();
    printf("%d passed, %d failed\n", checks - failures, failures);
    return failures ? 1 : 0;
}

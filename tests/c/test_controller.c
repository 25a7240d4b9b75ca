/* The controller through its C ABI, as a drive or another tool would call it. */
#include <math.h>
#include <inttypes.h>
#include <stdalign.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "contactroll_control.h"
#include "trace_reader.h"

/* The header's layout, pinned at compile time; crates/control/src/tests.rs pins the same
 * offsets on the Rust side (c_abi_layout_matches_the_header), so the two cannot drift. */
#define AT(type, field, offset) _Static_assert(offsetof(type, field) == (offset), #type "." #field)
AT(CrDriveParams, struct_size, 0); AT(CrDriveParams, reserved, 4);
AT(CrDriveParams, params.sample_time, 8); AT(CrDriveParams, params.encoder_resolution, 16);
AT(CrDriveParams, params.speed_filter_time_constant, 24); AT(CrDriveParams, params.suppression_time_constant, 32);
AT(CrDriveParams, params.integral_time, 40); AT(CrDriveParams, params.force_ramp, 48);
AT(CrDriveParams, params.peak_force, 56); AT(CrDriveParams, params.continuous_force, 64);
AT(CrDriveParams, params.thermal_time_constant, 72); AT(CrDriveParams, params.standstill_derating, 80);
AT(CrDriveParams, params.standstill_speed, 88); AT(CrDriveParams, params.velocity_limit, 96);
AT(CrDriveParams, params.computation_delay, 104);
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
    CHECK(p.struct_size == sizeof p && p.params.force_ramp == INFINITY && p.params.thermal_time_constant == 30.0
          && p.params.standstill_derating == 1.0 && p.params.computation_delay == 0, "ideal defaults");
    p.params.peak_force = 4000.0;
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
    p.params.force_ramp = -1.0;
    CHECK(cr_drive_init(c, &p) == CR_ERR_FORCE_RAMP, "negative force ramp");
    cr_drive_params_default(&p, T);
    p.params.peak_force = NAN;
    CHECK(cr_drive_init(c, &p) == CR_ERR_PEAK_FORCE, "NaN peak force");
    cr_drive_params_default(&p, T);
    p.params.standstill_derating = 1.5;
    CHECK(cr_drive_init(c, &p) == CR_ERR_STANDSTILL_DERATING, "derating 1.5");
    cr_drive_params_default(&p, T);
    p.params.computation_delay = 2;
    CHECK(cr_drive_init(c, &p) == CR_ERR_COMPUTATION_DELAY, "delay 2");
    CHECK(cr_drive_init(c, NULL) == CR_ERR_NULL, "null params");

    /* At run time: refused, the old parameters stay in force. */
    cr_drive_params_default(&p, T);
    p.params.peak_force = 1000.0;
    CHECK(cr_drive_init(c, &p) == CR_OK, "init");
    cr_drive_reset(c, 0.0, 0.0, 0.0);
    CrDriveParams bad = p;
    bad.params.peak_force = -5.0;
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
    p.params.computation_delay = 1;
    p.struct_size = offsetof(CrDriveParams, params.computation_delay);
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
    size_t older = offsetof(CrDriveParams, params.computation_delay);
    CHECK(cr_drive_params_fill((CrDriveParams *)buf, older, T) == CR_OK, "fill older");
    CHECK(buf[older] == 0xAB, "fill wrote past the caller's struct");
}

static void non_finite_inputs_trip_with_reason(void) {
    CrDriveController *c = (CrDriveController *)storage;
    CrDriveParams p;
    cr_drive_params_default(&p, T);
    p.params.force_ramp = 1e4; /* 1.25 N per sample */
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

/* The Rust controller's trace (crates/control-ffi/tests/trace.rs writes it: a set-point step
 * response, the peak limit, a velocity trip and its acknowledge) replayed through the C ABI:
 * every output must have the same bits. */
static void replays_the_rust_trace_bit_for_bit(const char *path) {
    FILE *f = fopen(path, "r");
    CHECK(f != NULL, "no reference trace %s (cargo test -p contactroll-control-ffi --test trace)",
          path);
    if (!f) return;
    CrDriveParams p;
    cr_drive_params_default(&p, T);
    char word[32];
    int ok = read_drive_params(f, &p);
    CrDriveController *c = (CrDriveController *)storage;
    CHECK(ok && cr_drive_init(c, &p) == CR_OK && cr_drive_reset(c, 0.0, 0.0, 0.0) == CR_OK,
          "trace parameters");
    int samples = 0, mismatches = 0, limited = 0, tripped = 0;
    while (ok && fscanf(f, "%31s", word) == 1) {
        if (strcmp(word, "acknowledge") == 0) {
            cr_drive_acknowledge(c);
            continue;
        }
        CrDriveInputs in;
        CrDriveOutputs want;
        unsigned en, lim, inf, err, code;
        ok = read_double(f, &in.position) && read_double(f, &in.force_set)
             && read_double(f, &in.damping_constant) && fscanf(f, "%u", &en) == 1
             && read_double(f, &want.force_command) && read_double(f, &want.speed_act)
             && read_double(f, &want.diff_speed) && read_double(f, &want.damping_force)
             && read_double(f, &want.force_set_ramped)
             && fscanf(f, "%u %u %u %u", &lim, &inf, &err, &code) == 4;
        if (!ok) break;
        in.damping_enabled = (uint8_t)en;
        CrDriveOutputs out;
        cr_drive_step(c, &in, &out);
        int same = memcmp(&out.force_command, &want.force_command, sizeof(double)) == 0
                   && memcmp(&out.speed_act, &want.speed_act, sizeof(double)) == 0
                   && memcmp(&out.diff_speed, &want.diff_speed, sizeof(double)) == 0
                   && memcmp(&out.damping_force, &want.damping_force, sizeof(double)) == 0
                   && memcmp(&out.force_set_ramped, &want.force_set_ramped, sizeof(double)) == 0
                   && out.limited == lim && out.in_force == inf && out.error == err
                   && out.error_code == code;
        if (!same && mismatches++ < 3)
            printf("sample %d: force %.17g (Rust %.17g), error %u (Rust %u)\n", samples,
                   out.force_command, want.force_command, out.error, err);
        limited |= out.limited;
        tripped |= out.error;
        samples++;
    }
    fclose(f);
    CHECK(ok, "trace unreadable after %d samples", samples);
    CHECK(mismatches == 0, "%d of %d samples differ from Rust", mismatches, samples);
    CHECK(samples > 1000 && limited && tripped, "trace too short: %d samples, limit %d, trip %d",
          samples, limited, tripped);
}

int main(int argc, char **argv) {
    sizes_match_the_library();
    damping_force_and_peak_limit();
    invalid_parameters_are_refused_with_their_code();
    params_struct_versions();
    non_finite_inputs_trip_with_reason();
    replays_the_rust_trace_bit_for_bit(argc > 1 ? argv[1] : "target/controller_trace.txt");
    printf("%d passed, %d failed\n", checks - failures, failures);
    return failures ? 1 : 0;
}

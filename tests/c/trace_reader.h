/* Reading the Rust traces (crates/control-ffi/tests/trace.rs): every double is the hex of its
 * bits, so a replay compares bits, not printed decimals. */
#ifndef CONTACTROLL_TRACE_READER_H
#define CONTACTROLL_TRACE_READER_H

#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include "contactroll_control.h"

/* One double written as the hex of its bits. */
static int read_double(FILE *f, double *x) {
    uint64_t bits;
    if (fscanf(f, "%" SCNx64, &bits) != 1) return 0;
    memcpy(x, &bits, sizeof *x);
    return 1;
}

/* The `params` line: the drive's parameters in the order of CrDriveParamValues, over the
 * defaults already in `p`. 1 if read whole. */
static int read_drive_params(FILE *f, CrDriveParams *p) {
    CrDriveParamValues *v = &p->params;
    double *fields[] = { &v->sample_time, &v->encoder_resolution, &v->speed_filter_time_constant,
                         &v->suppression_time_constant, &v->integral_time, &v->force_ramp,
                         &v->peak_force, &v->continuous_force, &v->thermal_time_constant,
                         &v->standstill_derating, &v->standstill_speed, &v->velocity_limit };
    char word[32];
    int ok = fscanf(f, "%31s", word) == 1 && strcmp(word, "params") == 0;
    for (size_t i = 0; ok && i < sizeof fields / sizeof fields[0]; i++) ok = read_double(f, fields[i]);
    unsigned delay = 0;
    ok = ok && fscanf(f, "%u", &delay) == 1;
    v->computation_delay = (uint8_t)delay;
    return ok;
}

#endif

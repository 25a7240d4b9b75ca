/* C floor of benchmarks/run.py: the lumped winder (paper Fig. 9, 10 states) with the same
 * sampled drive controller, hand-written, one classical RK4 step per controller sample, no
 * event location, recording decimated into a preallocated buffer. What a careful engineer
 * would write in C for this one model; the speed the native core is measured against.
 *
 *   gcc -O3 -o floor floor.c -lm && ./floor PARAMS.txt [RECORD.bin]
 *
 * PARAMS.txt: "key value" lines (written by benchmarks/run.py); "nip_k"/"nip_b"/"nip_r"
 * lines carry a table. Prints one JSON line: wall_s, samples, ns_per_sample, recorded and a
 * few end values (so the optimiser cannot drop the work).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAXTAB 64

typedef struct {
    double t0, t_end, T, record_every;
    double core_radius, growth, mass_per_r2;
    double m_w0, m_cw, m_s, m_p, c_w, b_w, c_s, b_s, c_p, b_p;
    double count, omega_cl;
    double force_set0, force_set, schedule_time, force_ramp, damping_constant;
    double encoder_resolution, speed_filter_tau, suppression_tau, peak_force, continuous_force;
    double thermal_tau, standstill_derating, standstill_speed, computation_delay;
    double sine_amp, sine_omega, sine_start, sine_target;
    int n_tab;
    double nip_r[MAXTAB], nip_k[MAXTAB], nip_b[MAXTAB];
} Params;

typedef struct {
    double pos_prev, speed_f, speed_c, ramped, delayed, ms;
} Drive;

/* Slowly varying values, refreshed once per sample. */
typedef struct {
    double inv_m[4], k_cw, b_cw, r_rate, growth0, cmd[2];
    double sine_phase0; /* omega (t_k - start) reduced, or NAN before start */
} Sample;

static double interp(const Params *p, const double *y, double x) {
    int n = p->n_tab;
    if (n == 1 || x <= p->nip_r[0]) return y[0];
    if (x >= p->nip_r[n - 1]) return y[n - 1];
    int i = 1;
    while (p->nip_r[i] <= x) i++;
    double x0 = p->nip_r[i - 1], x1 = p->nip_r[i];
    return y[i - 1] + (y[i] - y[i - 1]) * (x - x0) / (x1 - x0);
}

static double quantise(double x, double res) {
    if (res <= 0.0) return x;
    double c = x / res;
    return (double)(long long)(c + (c >= 0.0 ? 0.5 : -0.5)) * res;
}

static double gain(double T, double tau) { return tau <= 0.0 ? 1.0 : -expm1(-T / tau); }

/* Excitation force at local time tau, evaluated once per distinct RK4 stage time (tau = 0,
 * T/2, T): three sin() per sample, as a careful hand-written RK4 would. */
static void excitation(const Params *p, const Sample *s, double tau, double *e) {
    e[0] = e[1] = e[2] = e[3] = 0.0;
    if (!isnan(s->sine_phase0)) e[(int)p->sine_target] = p->sine_amp * sin(s->sine_phase0 + p->sine_omega * tau);
}

static void rhs(const Params *p, const Sample *s, double tau, const double *e, const double *y,
                double *dy) {
    double delta = s->growth0 + s->r_rate * tau + y[0] - y[1];
    double rate = s->r_rate + y[4] - y[5];
    double f_nip = 0.0;
    if (delta > 0.0) {
        double spring = s->k_cw * delta, damp = s->b_cw * rate;
        if (damp > spring) damp = spring;
        if (damp < -spring) damp = -spring;
        f_nip = spring + damp;
    }
    double f_s = p->c_s * (y[1] - y[2]) + p->b_s * (y[5] - y[6]);
    double f_mot = y[8] + y[9];
    dy[0] = y[4];
    dy[1] = y[5];
    dy[2] = y[6];
    dy[3] = y[7];
    dy[4] = (-p->c_w * y[0] - p->b_w * y[4] - f_nip + e[0]) * s->inv_m[0];
    dy[5] = (f_nip - f_s + e[1]) * s->inv_m[1];
    dy[6] = (f_s - f_mot + e[2]) * s->inv_m[2];
    dy[7] = (-p->c_p * y[3] - p->b_p * y[7] + f_mot + e[3]) * s->inv_m[3];
    dy[8] = p->omega_cl * (s->cmd[0] - y[8]);
    dy[9] = p->count > 1 ? p->omega_cl * (s->cmd[1] - y[9]) : 0.0;
}

static void read_params(const char *path, Params *p) {
    FILE *f = fopen(path, "r");
    if (!f) { perror(path); exit(2); }
    char key[64];
    double v;
    memset(p, 0, sizeof *p);
    while (fscanf(f, "%63s %lf", key, &v) == 2) {
#define K(name) if (!strcmp(key, #name)) { p->name = v; continue; }
        K(t0) K(t_end) K(T) K(record_every) K(core_radius) K(growth) K(mass_per_r2)
        K(m_w0) K(m_cw) K(m_s) K(m_p) K(c_w) K(b_w) K(c_s) K(b_s) K(c_p) K(b_p)
        K(count) K(omega_cl) K(force_set0) K(force_set) K(schedule_time) K(force_ramp)
        K(damping_constant) K(encoder_resolution) K(speed_filter_tau) K(suppression_tau)
        K(peak_force) K(continuous_force) K(thermal_tau) K(standstill_derating)
        K(standstill_speed) K(computation_delay) K(sine_amp) K(sine_omega) K(sine_start)
        K(sine_target)
#undef K
        if (!strcmp(key, "nip_r")) { p->nip_r[p->n_tab] = v; continue; }
        if (!strcmp(key, "nip_k")) { p->nip_k[p->n_tab] = v; continue; }
        if (!strcmp(key, "nip_b")) { p->nip_b[p->n_tab++] = v; continue; }
        fprintf(stderr, "unknown key %s\n", key);
        exit(2);
    }
    fclose(f);
}

int main(int argc, char **argv) {
    if (argc < 2) { fprintf(stderr, "usage: floor PARAMS.txt\n"); return 2; }
    Params p;
    read_params(argv[1], &p);
    const double T = p.T;
    long long n = llround((p.t_end - p.t0) / T);
    long long every = (long long)p.record_every;
    long long n_rec = n / every + 1;
    double *rec = malloc(sizeof(double) * 3 * n_rec);
    int nd = (int)p.count;
    double g_speed = gain(T, p.speed_filter_tau), g_supp = gain(T, p.suppression_tau);
    double g_th = gain(T, p.thermal_tau);
    double r0 = sqrt(p.core_radius * p.core_radius + p.growth * fmax(p.t0, 0.0));
    double F = p.force_set0, per = F / p.count;
    Sample s;
    s.k_cw = interp(&p, p.nip_k, r0);
    double y[10] = {0};
    y[3] = F / p.c_p;
    y[0] = -F / p.c_w;
    y[1] = y[0] - fmax(F, 0.0) / s.k_cw;
    y[2] = y[1] - F / p.c_s;
    y[5] = y[6] = p.growth / (2.0 * r0);
    y[8] = per;
    y[9] = nd > 1 ? per : 0.0;
    double y0[10];
    memcpy(y0, y, sizeof y);
    Drive d[2];
    for (int i = 0; i < 2; i++) {
        d[i].pos_prev = quantise(y[2] - y[3], p.encoder_resolution);
        d[i].speed_f = y[5];
        d[i].speed_c = p.suppression_tau > 0.0 ? y[5] : 0.0;
        d[i].ramped = d[i].delayed = per;
        d[i].ms = per * per;
    }
    s.inv_m[1] = 1.0 / p.m_cw;
    s.inv_m[2] = 1.0 / p.m_s;
    s.inv_m[3] = 1.0 / p.m_p;
    double sine_period = 2.0 * M_PI / p.sine_omega;
    long long k_rec = 0;
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long long k = 0; k < n; k++) {
        double t = p.t0 + (double)k * T;
        double fs = t >= p.schedule_time - 1e-9 * T ? p.force_set : p.force_set0;
        /* winding, refreshed per sample */
        double clock = fmax(t, 0.0);
        double r = sqrt(p.core_radius * p.core_radius + p.growth * clock);
        s.r_rate = p.growth / (2.0 * r);
        s.growth0 = r - r0;
        s.inv_m[0] = 1.0 / (p.m_w0 + p.mass_per_r2 * p.growth * clock);
        s.k_cw = interp(&p, p.nip_k, r);
        s.b_cw = interp(&p, p.nip_b, r);
        s.sine_phase0 = t >= p.sine_start ? p.sine_omega * fmod(t - p.sine_start, sine_period) : NAN;
        /* controllers */
        double x_act = y[2] - y[3];
        for (int i = 0; i < nd; i++) {
            Drive *c = &d[i];
            double x = quantise(x_act, p.encoder_resolution);
            double raw = (x - c->pos_prev) / T;
            c->pos_prev = x;
            c->speed_f += g_speed * (raw - c->speed_f);
            double diff = c->speed_f;
            if (p.suppression_tau > 0.0) {
                c->speed_c += g_supp * (c->speed_f - c->speed_c);
                diff = c->speed_f - c->speed_c;
            }
            double max_change = p.force_ramp / p.count * T, ch = fs / p.count - c->ramped;
            c->ramped += ch > max_change ? max_change : (ch < -max_change ? -max_change : ch);
            double dem = c->ramped + p.damping_constant / p.count * diff;
            double cont = p.continuous_force;
            if (fabs(c->speed_f) < p.standstill_speed) cont *= p.standstill_derating;
            double lim = p.peak_force;
            if (isfinite(cont) && c->ms >= cont * cont && cont < lim) lim = cont;
            double cmd = dem > lim ? lim : (dem < -lim ? -lim : dem);
            c->ms += g_th * (cmd * cmd - c->ms);
            if (p.computation_delay != 0.0) {
                s.cmd[i] = c->delayed;
                c->delayed = cmd;
            } else {
                s.cmd[i] = cmd;
            }
        }
        if (k % every == 0) {
            rec[3 * k_rec] = t;
            rec[3 * k_rec + 1] = y[1] - y0[1];
            rec[3 * k_rec + 2] = s.growth0 + y[0] - y[1];
            k_rec++;
        }
        /* one RK4 step over the sample, local time tau in [0, T] */
        double k1[10], k2[10], k3[10], k4[10], yt[10], e0[4], eh[4], e1[4];
        excitation(&p, &s, 0.0, e0);
        excitation(&p, &s, 0.5 * T, eh);
        excitation(&p, &s, T, e1);
        rhs(&p, &s, 0.0, e0, y, k1);
        for (int j = 0; j < 10; j++) yt[j] = y[j] + 0.5 * T * k1[j];
        rhs(&p, &s, 0.5 * T, eh, yt, k2);
        for (int j = 0; j < 10; j++) yt[j] = y[j] + 0.5 * T * k2[j];
        rhs(&p, &s, 0.5 * T, eh, yt, k3);
        for (int j = 0; j < 10; j++) yt[j] = y[j] + T * k3[j];
        rhs(&p, &s, T, e1, yt, k4);
        for (int j = 0; j < 10; j++) y[j] += T / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    double wall = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
    printf("{\"wall_s\": %.6f, \"samples\": %lld, \"ns_per_sample\": %.3f, \"recorded\": %lld, "
           "\"x_cw_end\": %.12e, \"delta_end\": %.12e}\n",
           wall, n, wall * 1e9 / (double)n, k_rec, rec[3 * (k_rec - 1) + 1], rec[3 * (k_rec - 1) + 2]);
    if (argc > 2) { /* optional: the recorded (t, x_cw, delta) rows as raw doubles */
        FILE *out = fopen(argv[2], "wb");
        if (!out) { perror(argv[2]); return 2; }
        fwrite(rec, sizeof(double), 3 * (size_t)k_rec, out);
        fclose(out);
    }
    free(rec);
    return 0;
}

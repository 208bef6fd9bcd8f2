#include "schedule.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void fail(char *error, size_t size, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vsnprintf(error, size, format, args);
    va_end(args);
}

/* Read `count` numbers after the keyword of line `line` (already read into buf). */
static int read_numbers(FILE *f, double *out, size_t count) {
    for (size_t k = 0; k < count; k++)
        if (fscanf(f, "%lf", &out[k]) != 1 || !isfinite(out[k])) return 0;
    return 1;
}

#define WORD_SIZE 32  /* a keyword and its terminator: read with %31s */

static int expect_word(FILE *f, const char *word) {
    char buf[WORD_SIZE];
    return fscanf(f, "%31s", buf) == 1 && strcmp(buf, word) == 0;
}

static int skip_line(FILE *f) {
    int c;
    while ((c = fgetc(f)) != EOF && c != '\n') {}
    return c == '\n';
}

Schedule *schedule_load(const char *path, char *error, size_t size) {
    FILE *f = fopen(path, "r");
    if (!f) {
        fail(error, size, "%s: cannot open the schedule", path);
        return NULL;
    }
    Schedule *s = calloc(1, sizeof(Schedule));
    int version = 0, rows = 0, cols = 0, prows = 0, pcols = 0;
    double omega[N_TWIST * N_TWIST], pinv[N_TWIST * N_TWIST], online[N_ONLINE];
    size_t n = 0, k = 0;
    if (!s) goto oom;
    if (!expect_word(f, "vic-schedule") || fscanf(f, "%d", &version) != 1 ||
        version != SCHEDULE_VERSION) {
        fail(error, size, "%s: line 1: not a version %d vic schedule (fit it again)", path,
             SCHEDULE_VERSION);
        goto bad;
    }
    skip_line(f);
    if (!expect_word(f, "meta") || !skip_line(f)) {
        fail(error, size, "%s: line 2: expected 'meta'", path);
        goto bad;
    }
    if (!expect_word(f, "omega") || fscanf(f, "%d %d", &rows, &cols) != 2 || rows != N_TWIST ||
        cols < 1 || cols > N_TWIST || !read_numbers(f, omega, (size_t)(rows * cols))) {
        fail(error, size, "%s: line 3: expected 'omega %d R' and %d R numbers (R in 1..%d)", path,
             N_TWIST, N_TWIST, N_TWIST);
        goto bad;
    }
    if (!expect_word(f, "omega_pinv") || fscanf(f, "%d %d", &prows, &pcols) != 2 ||
        prows != cols || pcols != N_TWIST || !read_numbers(f, pinv, (size_t)(prows * pcols))) {
        fail(error, size, "%s: line 4: expected 'omega_pinv %d %d' and its numbers", path, cols,
             N_TWIST);
        goto bad;
    }
    if (!expect_word(f, "online") || !read_numbers(f, online, N_ONLINE)) {
        fail(error, size, "%s: line 5: expected 'online' and %d numbers", path, N_ONLINE);
        goto bad;
    }
#define TAKE_ONLINE(name) s->online.name = online[k++];
    SCHEDULE_ONLINE(TAKE_ONLINE)
    if (!expect_word(f, "columns") || !skip_line(f) || !expect_word(f, "samples") ||
        fscanf(f, "%zu", &n) != 1 || n < 2) {
        fail(error, size, "%s: lines 6-7: expected 'columns ...' and 'samples N' (N >= 2)", path);
        goto bad;
    }
    s->r = cols;
    for (int i = 0; i < N_TWIST; i++)
        for (int j = 0; j < N_TWIST; j++) {
            double sum = 0;
            for (int m = 0; m < cols; m++) sum += omega[i * cols + m] * pinv[m * N_TWIST + j];
            s->projector[i * N_TWIST + j] = sum;
        }
    s->samples = calloc(n, sizeof(Sample));
    if (!s->samples) goto oom;
    for (k = 0; k < n; k++) {
        double row[SCHEDULE_WIDTH];
        size_t line = k + SCHEDULE_HEADER_LINES + 1;
        if (!read_numbers(f, row, SCHEDULE_WIDTH)) {
            fail(error, size, "%s: line %zu: expected %d finite numbers", path, line,
                 SCHEDULE_WIDTH);
            goto bad;
        }
        Sample *p = &s->samples[k];
#define TAKE_COLUMN(name, first, count) memcpy(&p->name, row + (first), (count) * sizeof(double));
        SCHEDULE_COLUMNS(TAKE_COLUMN)
        if (k > 0 && !(p->t > s->samples[k - 1].t)) {
            fail(error, size, "%s: line %zu: times must increase", path, line);
            goto bad;
        }
    }
    s->n = n;
    fclose(f);
    return s;
oom:
    fail(error, size, "%s: out of memory", path);
bad:
    fclose(f);
    schedule_free(s);
    return NULL;
}

void schedule_free(Schedule *s) {
    if (!s) return;
    free(s->samples);
    free(s);
}

/* a Sample is its SCHEDULE_WIDTH columns, doubles without padding (schedule_sample lerps it whole) */
typedef char sample_is_its_columns[sizeof(Sample) == SCHEDULE_WIDTH * sizeof(double) ? 1 : -1];

static void lerp(const double *restrict a, const double *restrict b, double w, size_t n,
                 double *restrict out) {
    for (size_t i = 0; i < n; i++) out[i] = a[i] + w * (b[i] - a[i]);
}

/* The interval lo of samples[lo].t <= t < samples[lo + 1].t, for first.t < t < last.t. */
static size_t interval(const Schedule *s, double t, size_t hint) {
    for (size_t lo = hint; lo < hint + 2 && lo + 1 < s->n; lo++)
        if (s->samples[lo].t <= t && t < s->samples[lo + 1].t) return lo;
    size_t lo = 0, hi = s->n - 1;  /* samples[lo].t <= t < samples[hi].t */
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (s->samples[mid].t <= t) lo = mid; else hi = mid;
    }
    return lo;
}

void schedule_sample(const Schedule *s, double t, size_t *hint, Sample *out) {
    const Sample *first = &s->samples[0], *last = &s->samples[s->n - 1];
    if (t <= first->t) { *out = *first; return; }
    if (t >= last->t) { *out = *last; return; }
    size_t lo = *hint = interval(s, t, *hint);
    const Sample *a = &s->samples[lo], *b = &s->samples[lo + 1];
    double w = (t - a->t) / (b->t - a->t);
    /* every column at once (a Sample is SCHEDULE_WIDTH doubles): one loop the compiler
       vectorises, not one per column */
    lerp((const double *)a, (const double *)b, w, SCHEDULE_WIDTH, (double *)out);
    out->t = t;
    /* the quaternion on the nearer cover, normalised */
    double dot = 0, qb[4], norm = 0;
    for (int i = 0; i < 4; i++) dot += a->ref_quat[i] * b->ref_quat[i];
    for (int i = 0; i < 4; i++) qb[i] = dot < 0 ? -b->ref_quat[i] : b->ref_quat[i];
    lerp(a->ref_quat, qb, w, 4, out->ref_quat);
    for (int i = 0; i < 4; i++) norm += out->ref_quat[i] * out->ref_quat[i];
    norm = sqrt(norm);
    for (int i = 0; i < 4; i++) out->ref_quat[i] /= norm;
}

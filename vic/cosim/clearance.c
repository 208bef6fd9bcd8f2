/* The whole arm's clearance from spheres (vic/cosim/clearance.py), in C: the numbers of
 * vic.model.geometry's numpy (docs/model.md), which the summary's tally measures at every
 * step of a run. numpy pays a temporary array per shape, per operation; here a step's
 * frames and distances stay in registers.
 *
 * The arm comes as flat arrays (clearance.py builds them from the URDF): frames posed parents
 * first, each a fixed transform from its parent and, if a revolute joint moves it, a rotation
 * about its axis; shapes fixed in a frame, each measured by its exact signed distance.
 * A transform is 12 doubles: R (3 x 3, row-major), then the origin p; it maps a point x of
 * its frame to R x + p.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

enum { SPHERE, CAPSULE, CYLINDER, BOX, HULL };

typedef struct {
    size_t n_joints;         /* the width of q */
    size_t n_frames;         /* frame 0 is the base (identity) */
    const int64_t *parent;   /* (n_frames) the frame it hangs off (frame 0: unused) */
    const int64_t *joint;    /* (n_frames) the column of q that turns it, or -1 */
    const double *offset;    /* (n_frames, 12) from its parent, before the joint's rotation */
    const double *axis;      /* (n_frames, 3) the joint's unit axis in the frame */
    size_t n_shapes;
    const int64_t *frame;    /* (n_shapes) the frame it is fixed in */
    const int64_t *kind;     /* (n_shapes) SPHERE .. HULL */
    const double *pose;      /* (n_shapes, 12) in its frame */
    const double *size;      /* (n_shapes, 3) radius [, half length]; a box's half extents */
    const int64_t *hull;     /* (n_shapes, 4) first plane, planes, first triangle, triangles */
    const double *planes;    /* (P, 4) outward unit normal, offset: n . x + d */
    const double *triangles; /* (T, 12) corners a, b, c and the unit normal */
    const double *bound;     /* (n_shapes, 4) a ball holding the shape: centre, radius */
    double hull_margin;      /* m: PyBullet's collision margin around a hull */
    double *frames;          /* (n_frames, 12) work space */
} Arm;

static double dot(const double *a, const double *b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* out = a composed with b (both transforms). */
static void compose(const double *a, const double *b, double *out) {
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
        out[9 + i] = a[3 * i] * b[9] + a[3 * i + 1] * b[10] + a[3 * i + 2] * b[11] + a[9 + i];
    }
}

/* The transform `fixed` turned by `angle` about its unit `axis`: R Rot (Rodrigues), p. */
static void turn(const double *fixed, const double *axis, double angle, double *out) {
    double s = sin(angle), c = 1 - cos(angle), x = axis[0], y = axis[1], z = axis[2];
    double r[9] = {1 - c * (y * y + z * z), -s * z + c * x * y, s * y + c * x * z,
                   s * z + c * x * y, 1 - c * (x * x + z * z), -s * x + c * y * z,
                   -s * y + c * x * z, s * x + c * y * z, 1 - c * (x * x + y * y)};
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            out[3 * i + j] = fixed[3 * i] * r[j] + fixed[3 * i + 1] * r[3 + j] +
                             fixed[3 * i + 2] * r[6 + j];
        out[9 + i] = fixed[9 + i];
    }
}

/* The point x (in the base frame) in the frame of transform t: R^T (x - p). */
static void into(const double *t, const double *x, double *out) {
    double v[3] = {x[0] - t[9], x[1] - t[10], x[2] - t[11]};
    for (int i = 0; i < 3; i++)
        out[i] = t[i] * v[0] + t[3 + i] * v[1] + t[6 + i] * v[2];
}

static void pose_frames(const Arm *arm, const double *q) {
    static const double identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    for (int i = 0; i < 12; i++)
        arm->frames[i] = identity[i];
    for (size_t f = 1; f < arm->n_frames; f++) {
        double *out = arm->frames + 12 * f;
        if (arm->joint[f] < 0) {
            compose(arm->frames + 12 * arm->parent[f], arm->offset + 12 * f, out);
        } else {
            double fixed[12];
            compose(arm->frames + 12 * arm->parent[f], arm->offset + 12 * f, fixed);
            turn(fixed, arm->axis + 3 * f, q[arm->joint[f]], out);
        }
    }
}

/* The distance of p from the segment a -> b. */
static double segment(const double *p, const double *a, const double *b) {
    double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double t = dot(ap, ab) / fmax(dot(ab, ab), 1e-30);
    t = fmin(fmax(t, 0), 1);
    double d[3] = {ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]};
    return sqrt(dot(d, d));
}

/* The distance of p from a triangle (a, b, c, unit normal n): from its plane if the foot
 * of p on it is inside, else from the nearest edge. */
static double triangle(const double *p, const double *t) {
    const double *a = t, *b = t + 3, *c = t + 6, *n = t + 9;
    double ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double height = dot(ap, n);
    double foot[3] = {p[0] - height * n[0], p[1] - height * n[1], p[2] - height * n[2]};
    const double *corners[4] = {a, b, c, a};
    int inside = 1;
    for (int e = 0; e < 3; e++) {
        const double *u = corners[e], *v = corners[e + 1];
        double uv[3] = {v[0] - u[0], v[1] - u[1], v[2] - u[2]};
        double uf[3] = {foot[0] - u[0], foot[1] - u[1], foot[2] - u[2]};
        double side[3] = {uv[1] * uf[2] - uv[2] * uf[1], uv[2] * uf[0] - uv[0] * uf[2],
                          uv[0] * uf[1] - uv[1] * uf[0]};
        inside &= dot(side, n) >= 0;
    }
    if (inside)
        return fabs(height);
    return fmin(fmin(segment(p, a, b), segment(p, b, c)), segment(p, c, a));
}

/* A convex hull's signed distance: outside, from its nearest triangle; inside, the largest
 * face-plane distance (minus the depth to the nearest face). That plane distance is a lower
 * bound outside too: above `enough` it is returned as it is (not nearer than needed). */
static double hull(const Arm *arm, const int64_t *h, const double *p, double enough) {
    double inside = -INFINITY;
    for (int64_t i = h[0]; i < h[0] + h[1]; i++)
        inside = fmax(inside, dot(arm->planes + 4 * i, p) + arm->planes[4 * i + 3]);
    if (!(inside > 0) || inside > enough)
        return inside;
    double out = INFINITY;
    for (int64_t i = h[2]; i < h[2] + h[3]; i++)
        out = fmin(out, triangle(p, arm->triangles + 12 * i));
    return out;
}

/* The signed distance of p (in the shape's frame) from the shape's surface; a hull's only
 * down to `enough` (above it, a lower bound). */
static double signed_distance(const Arm *arm, size_t s, const double *p, double enough) {
    const double *size = arm->size + 3 * s;
    double ex[3];
    switch (arm->kind[s]) {
    case SPHERE:
        return sqrt(dot(p, p)) - size[0];
    case CAPSULE: {
        double z = p[2] - fmin(fmax(p[2], -size[1]), size[1]);
        return sqrt(p[0] * p[0] + p[1] * p[1] + z * z) - size[0];
    }
    case CYLINDER: {
        /* sqrt, not hypot: these lengths are far from overflow, and hypot is 5 times slower */
        double r = sqrt(p[0] * p[0] + p[1] * p[1]) - size[0], h = fabs(p[2]) - size[1];
        double ro = r > 0 ? r : 0, ho = h > 0 ? h : 0, inner = r > h ? r : h;
        return sqrt(ro * ro + ho * ho) + (inner < 0 ? inner : 0);
    }
    case BOX:
        for (int i = 0; i < 3; i++)
            ex[i] = fabs(p[i]) - size[i];
        {
            double out[3] = {fmax(ex[0], 0), fmax(ex[1], 0), fmax(ex[2], 0)};
            return sqrt(dot(out, out)) + fmin(fmax(fmax(ex[0], ex[1]), ex[2]), 0);
        }
    default:
        return hull(arm, arm->hull + 4 * s, p, enough + arm->hull_margin) - arm->hull_margin;
    }
}

/* A shape whose ball's distance exceeds the best so far by this (m) cannot be closer: the
 * slack covers rounding, so skipping it never changes the answer. */
#define SLACK 1e-9

/* At n steps of joint angles q (n, n_joints) and k spheres' centres (n, k, 3) m, radii (k)
 * m: the arm's clearance best (n, k) m (negative: inside) and the index of the shape
 * closest to each sphere, which (n, k) (the first of equals). A clearance of `ceiling` or
 * more is given as `ceiling` with index 0 (INFINITY: every clearance exact). A shape is
 * measured exactly only where its bounding ball comes nearer than the best so far, its
 * distance a lower bound of the shape's. */
void clearance_measure(const Arm *arm, size_t n, const double *q, size_t k,
                       const double *centres, const double *radii, double ceiling,
                       double *best, int64_t *which) {
    for (size_t t = 0; t < n; t++) {
        pose_frames(arm, q + t * arm->n_joints);
        for (size_t o = 0; o < k; o++) {
            best[t * k + o] = ceiling;
            which[t * k + o] = 0;
        }
        for (size_t s = 0; s < arm->n_shapes; s++) {
            const double *frame = arm->frames + 12 * arm->frame[s], *ball = arm->bound + 4 * s;
            for (size_t o = 0; o < k; o++) {
                double in_frame[3], local[3];
                into(frame, centres + 3 * (t * k + o), in_frame);
                into(arm->pose + 12 * s, in_frame, local);
                double off[3] = {local[0] - ball[0], local[1] - ball[1], local[2] - ball[2]};
                if (sqrt(dot(off, off)) - ball[3] - radii[o] > best[t * k + o] + SLACK)
                    continue;
                double d = signed_distance(arm, s, local, best[t * k + o] + radii[o] + SLACK) -
                           radii[o];
                if (d < best[t * k + o]) {
                    best[t * k + o] = d;
                    which[t * k + o] = (int64_t)s;
                }
            }
        }
    }
}

/* C kernels for RayGeometry.scan and RayGeometry.cast_rays (sim/sensors/raycast.py), the camera's
 * pixel counting and the blob finder's face columns; loaded by sim/sensors/ray_native.py.
 *
 * Each function does the float operations of its numba twin in sim/sensors/ray_kernels.py (and so
 * of the numpy reference, sim/sensors/ray_reference.py) one element at a time, in the same order: only
 * +, -, *, /, comparisons, floor, ceil, fmod, fabs and sqrt, all exact or correctly rounded in
 * IEEE double arithmetic. The compiler flags (config/kernels.yaml) forbid fast-math and the
 * fusing of a multiply and an add, so the results are those of the reference bit for bit.
 * arctan2, hypot, arcsin, cos and sin are evaluated by numpy in the wrappers and passed in.
 *
 * Python's min(a, b) keeps a unless b < a, max(a, b) keeps a unless b > a (NaN operands
 * follow from that); py_min/py_max below are those rules. Arrays are C-contiguous doubles:
 * edges (n_e x 4: x1, y1, x2, y2), circles (n_c x 3: x, y, r), faces (n_f x 6).
 *
 * The exported rk_* functions at the end take their arguments in structs that ray_native.py
 * packs (one pointer per argument list: ctypes converts each argument of a call at a cost,
 * so a call of two pointers is much cheaper than one of twenty values). Every field is 8
 * bytes, so the structs have no padding.
 */

#include <math.h>
#include <stdint.h>

#define PI 3.141592653589793
#define TWO_PI (2.0 * PI)

static double py_min(double a, double b) { return b < a ? b : a; }

static double py_max(double a, double b) { return b > a ? b : a; }

/* Python's and numpy's float a % b: fmod's result moved to the sign of b; a zero takes b's
 * sign. */
static double py_mod(double a, double b)
{
    double mod = fmod(a, b);
    if (mod != 0.0) {
        if ((b < 0.0) != (mod < 0.0))
            mod += b;
    } else {
        mod = copysign(0.0, b);
    }
    return mod;
}

/* ray_reference.beam_range for one interval [lo, lo + span]: the first and last beam index,
 * 0 (nothing to draw) when the interval misses the fan. */
static int first_beam(double lo, double span, double half_fan, double step, int64_t count,
                      int64_t *i0, int64_t *i1)
{
    lo = py_mod(lo + PI, TWO_PI) - PI;
    if (lo + span - TWO_PI >= -half_fan)
        lo = lo - TWO_PI;
    double a = py_max(ceil((lo + half_fan) / step - 1e-9), 0.0);
    double b = py_min(floor((lo + span + half_fan) / step + 1e-9), (double)(count - 1));
    if (!(a <= b))  /* empty, or NaN bounds: no beam */
        return 0;
    *i0 = (int64_t)a;
    *i1 = (int64_t)b;
    return 1;
}

/* The front-facing edges in range (their indices into kept, the count returned) and the
 * arguments of the arctan2 calls: the circles' centres first, then each kept edge's ends. */
static int64_t scan_prepare(const double *e, const double *ex, const double *ey, const double *nx,
                     const double *ny, int64_t n_e, const double *circles, int64_t n_c,
                     double ox, double oy, double max_range, double *ys, double *xs,
                     int64_t *kept)
{
    for (int64_t j = 0; j < n_c; j++) {
        xs[j] = circles[3 * j] - ox;
        ys[j] = circles[3 * j + 1] - oy;
    }
    double r2 = max_range * max_range;
    int64_t k = 0;
    for (int64_t i = 0; i < n_e; i++) {
        double x1 = e[4 * i] - ox;
        double y1 = e[4 * i + 1] - oy;
        if (!((x1 * nx[i] + y1 * ny[i]) < 0.0))
            continue;
        double den = ex[i] * ex[i] + ey[i] * ey[i];
        double t = -(x1 * ex[i] + y1 * ey[i]) / den;
        if (t < 0.0)
            t = 0.0;
        else if (t > 1.0)
            t = 1.0;
        double px = x1 + t * ex[i];
        double py = y1 + t * ey[i];
        if (!(px * px + py * py < r2))
            continue;
        kept[k] = i;
        xs[n_c + 2 * k] = x1;
        ys[n_c + 2 * k] = y1;
        xs[n_c + 2 * k + 1] = x1 + ex[i];
        ys[n_c + 2 * k + 1] = y1 + ey[i];
        k++;
    }
    return k;
}

/* Draw the kept edges and the circles in range into the beams they span: best (count) gets
 * each beam's range, inf beyond max_range. cos_b and sin_b are scratch of count doubles. */
static void scan_beams(const double *e, const double *ex, const double *ey, const double *circles,
                int64_t n_c, double ox, double oy, double start, double start_cos,
                double start_sin, double step, int64_t count, double max_range,
                const double *tc, const double *ts, const int64_t *kept, int64_t n_kept,
                const double *ang, const double *dist, const double *half, double *best,
                double *cos_b, double *sin_b)
{
    double half_fan = (double)(count - 1) * step / 2.0;
    for (int64_t b = 0; b < count; b++) {
        best[b] = INFINITY;
        cos_b[b] = tc[b] * start_cos - ts[b] * start_sin;
        sin_b[b] = ts[b] * start_cos + tc[b] * start_sin;
    }
    double centre = start + half_fan;
    int64_t i0, i1;
    for (int64_t k = 0; k < n_kept; k++) {
        int64_t i = kept[k];
        double qx = e[4 * i] - ox;
        double qy = e[4 * i + 1] - oy;
        double sx = ex[i];
        double sy = ey[i];
        double a1 = ang[n_c + 2 * k] - centre;
        double a2 = ang[n_c + 2 * k + 1] - centre;
        double d = py_mod(a2 - a1 + PI, TWO_PI) - PI;
        double lo = d >= 0.0 ? a1 : a1 + d;
        if (!first_beam(lo, fabs(d), half_fan, step, count, &i0, &i1))
            continue;
        double num = qx * sy - qy * sx;
        for (int64_t b = i0; b <= i1; b++) {
            double tt = num / (cos_b[b] * sy - sin_b[b] * sx);
            if (tt > 0.0 && tt < best[b])
                best[b] = tt;
        }
    }
    for (int64_t j = 0; j < n_c; j++) {
        double cx = circles[3 * j] - ox;
        double cy = circles[3 * j + 1] - oy;
        double r = circles[3 * j + 2];
        if (!(dist[j] - r < max_range && dist[j] > r))
            continue;
        double lo = ang[j] - centre - half[j];
        if (!first_beam(lo, 2.0 * half[j], half_fan, step, count, &i0, &i1))
            continue;
        double c2 = cx * cx + cy * cy - r * r;
        for (int64_t b = i0; b <= i1; b++) {
            double bb = cos_b[b] * cx + sin_b[b] * cy;
            double disc = bb * bb - c2;
            if (disc >= 0.0) {
                double tt = bb - sqrt(py_max(disc, 0.0));
                if (tt < best[b])
                    best[b] = tt;
            }
        }
    }
    for (int64_t b = 0; b < count; b++)
        if (best[b] > max_range)
            best[b] = INFINITY;
}

/* RayGeometry.cast_rays for n rays (origins ox, oy; unit directions ca, sa); lim holds one
 * max_range per ray (n_lim > 1) or one for all. sel is scratch of n_e bytes. */
static void cast_rays_kernel(const double *e, int64_t n_e, const double *nx, const double *ny,
                      const double *length, const double *circles, int64_t n_c,
                      const double *ox, const double *oy, const double *ca, const double *sa,
                      int64_t n, const double *lim, int64_t n_lim, int cull, double mx,
                      double my, double spread, double *best, unsigned char *sel)
{
    int per_ray = n_lim > 1;
    for (int64_t j = 0; j < n_e; j++)
        sel[j] = 1;
    if (cull && n_e) {
        double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
        for (int64_t i = 0; i < n; i++) {
            double m = per_ray ? lim[i] : lim[0];
            double ex_ = ox[i] + m * ca[i];
            double ey_ = oy[i] + m * sa[i];
            x0 = py_min(py_min(x0, ox[i]), ex_);
            x1 = py_max(py_max(x1, ox[i]), ex_);
            y0 = py_min(py_min(y0, oy[i]), ey_);
            y1 = py_max(py_max(y1, oy[i]), ey_);
        }
        for (int64_t j = 0; j < n_e; j++) {
            const double *q = e + 4 * j;
            int ok = (py_max(q[0], q[2]) >= x0 && py_min(q[0], q[2]) <= x1
                      && py_max(q[1], q[3]) >= y0 && py_min(q[1], q[3]) <= y1);
            if (ok) {
                double sd = ((q[0] - mx) * nx[j] + (q[1] - my) * ny[j]) / length[j];
                ok = sd < 0.0 || fabs(sd) <= spread + 1e-9;
            }
            sel[j] = (unsigned char)ok;
        }
    }
    for (int64_t i = 0; i < n; i++) {
        double c = ca[i];
        double s = sa[i];
        double out = INFINITY;
        for (int64_t j = 0; j < n_e; j++) {
            if (!sel[j])
                continue;
            const double *q = e + 4 * j;
            double qx = q[0] - ox[i];
            double qy = q[1] - oy[i];
            double sx = q[2] - q[0];
            double sy = q[3] - q[1];
            double inv = 1.0 / (c * sy - s * sx);
            double tt = (qx * sy - qy * sx) * inv;
            double ss = (qx * s - qy * c) * inv;
            if (ss >= 0.0 && ss <= 1.0 && tt >= 0.0 && tt < out)
                out = tt;
        }
        for (int64_t j = 0; j < n_c; j++) {
            double cx = circles[3 * j] - ox[i];
            double cy = circles[3 * j + 1] - oy[i];
            double r = circles[3 * j + 2];
            double b = c * cx + s * cy;
            double disc = b * b - (cx * cx + cy * cy - r * r);
            if (!(disc >= 0.0))
                continue;
            double root = sqrt(disc);
            double t = b - root;
            if (!(t >= 0.0))
                t = b + root;
            if (t >= 0.0 && t < out)
                out = t;
        }
        double m = per_ray ? lim[i] : lim[0];
        best[i] = out > m ? INFINITY : out;
    }
}

/* ray_reference.pixel_columns over columns c0..c1: out gets (area, sum_x, sum_y, left, right,
 * top, bottom), the integers as exact doubles (the sums are of integers and halves). */
static void pixel_columns(int64_t c0, int64_t c1, double ua, double span, double wa, double wb,
                   double cv, double f_top, double f_bottom, int64_t height, double *out)
{
    int64_t area = 0, left = 0, right = 0, top = 0, bottom = 0;
    double sum_x = 0.0, sum_y = 0.0;
    for (int64_t c = c0; c <= c1; c++) {
        double t = span > 0 ? ((double)c + 0.5 - ua) / span : 0.0;
        double w = wa + (wb - wa) * t;
        double r0 = py_max(ceil(cv - f_top * w - 0.5), 0.0);
        double r1 = py_min(floor(cv - f_bottom * w - 0.5), (double)(height - 1));
        double n = r1 - r0 + 1.0;
        if (!(n > 0.0))
            continue;
        if (area == 0) {
            left = c;
            top = (int64_t)r0;
            bottom = (int64_t)r1;
        }
        right = c;
        if ((int64_t)r0 < top)
            top = (int64_t)r0;
        if ((int64_t)r1 > bottom)
            bottom = (int64_t)r1;
        area += (int64_t)n;
        sum_x += (double)c * n;
        sum_y += (r0 + r1) / 2.0 * n;
    }
    out[0] = (double)area;
    out[1] = sum_x;
    out[2] = sum_y;
    out[3] = (double)left;
    out[4] = (double)right;
    out[5] = (double)top;
    out[6] = (double)bottom;
}

/* ray_reference.face_columns: for each of the w column rays (ca, sa) from (cx, cy), the
 * nearest face seen from its front and not wholly behind the heading (fx, fy), within the
 * solid hit + eps and range_max (face -1, dist inf: none). */
static void face_columns_kernel(const double *faces, int64_t n_f, double cx, double cy, double fx,
                         double fy, const double *ca, const double *sa, int64_t w,
                         const double *solid, double range_max, double eps, int64_t *face,
                         double *dist)
{
    for (int64_t k = 0; k < w; k++) {
        face[k] = -1;
        dist[k] = INFINITY;
    }
    for (int64_t j = 0; j < n_f; j++) {
        const double *f = faces + 6 * j;
        double x1 = f[0] - cx;
        double y1 = f[1] - cy;
        double x2 = f[2] - cx;
        double y2 = f[3] - cy;
        if (!(x1 * f[4] + y1 * f[5] < 0.0))
            continue;
        if (!(x1 * fx + y1 * fy > 0.0 || x2 * fx + y2 * fy > 0.0))
            continue;
        double ex = f[2] - f[0];
        double ey = f[3] - f[1];
        for (int64_t k = 0; k < w; k++) {
            double c = ca[k];
            double s = sa[k];
            double denom = c * ey - s * ex;
            double t = (x1 * ey - y1 * ex) / denom;
            double u = (x1 * s - y1 * c) / denom;
            if (!(u >= 0.0 && u <= 1.0 && t > 0.0 && isfinite(t)))
                continue;
            if (t < dist[k]) {
                dist[k] = t;
                face[k] = j;
            }
        }
    }
    for (int64_t k = 0; k < w; k++)
        if (face[k] >= 0 && !(dist[k] <= solid[k] + eps && dist[k] <= range_max)) {
            face[k] = -1;
            dist[k] = INFINITY;
        }
}

/* ---- entry points ------------------------------------------------------------------------ */

struct space {  /* a geometry's arrays and a scan's scratch (ray_native._Space) */
    const double *e, *ex, *ey, *nx, *ny, *length, *circles;
    int64_t n_e, n_c;
    double *xs, *ys, *ang, *dist, *half;  /* xs, ys, ang: n_c + 2 n_e; dist, half: n_c */
    int64_t *kept;  /* n_e */
    unsigned char *sel;  /* n_e */
    double *cos_b, *sin_b;  /* the widest scan's count */
    int64_t n_kept;  /* set by rk_scan_prepare, read by rk_scan_beams */
};

struct scan_args {
    double ox, oy, start, start_cos, start_sin, step, max_range;
    int64_t count;
    const double *tc, *ts;
    double *best;
};

struct cast_args {
    const double *ox, *oy, *ca, *sa;
    int64_t n;
    const double *lim;
    int64_t n_lim, cull;
    double mx, my, spread;
    double *best;
};

struct face_args {
    const double *faces;
    int64_t n_f;
    double cx, cy, fx, fy;
    const double *ca, *sa;
    int64_t w;
    const double *solid;
    double range_max, eps;
    int64_t *face;
    double *dist;
};

struct pixel_args {
    int64_t c0, c1;
    double ua, span, wa, wb, cv, f_top, f_bottom;
    int64_t height;
    double *out;
};

int64_t rk_scan_prepare(struct space *s, const struct scan_args *a)
{
    s->n_kept = scan_prepare(s->e, s->ex, s->ey, s->nx, s->ny, s->n_e, s->circles, s->n_c,
                             a->ox, a->oy, a->max_range, s->ys, s->xs, s->kept);
    return s->n_kept;
}

void rk_scan_beams(const struct space *s, const struct scan_args *a)
{
    scan_beams(s->e, s->ex, s->ey, s->circles, s->n_c, a->ox, a->oy, a->start, a->start_cos,
               a->start_sin, a->step, a->count, a->max_range, a->tc, a->ts, s->kept, s->n_kept,
               s->ang, s->dist, s->half, a->best, s->cos_b, s->sin_b);
}

void rk_cast_rays(const struct space *s, const struct cast_args *a)
{
    cast_rays_kernel(s->e, s->n_e, s->nx, s->ny, s->length, s->circles, s->n_c, a->ox, a->oy,
                     a->ca, a->sa, a->n, a->lim, a->n_lim, (int)a->cull, a->mx, a->my,
                     a->spread, a->best, s->sel);
}

void rk_face_columns(const struct face_args *a)
{
    face_columns_kernel(a->faces, a->n_f, a->cx, a->cy, a->fx, a->fy, a->ca, a->sa, a->w,
                        a->solid, a->range_max, a->eps, a->face, a->dist);
}

void rk_pixel_columns(const struct pixel_args *a)
{
    pixel_columns(a->c0, a->c1, a->ua, a->span, a->wa, a->wb, a->cv, a->f_top, a->f_bottom,
                  a->height, a->out);
}

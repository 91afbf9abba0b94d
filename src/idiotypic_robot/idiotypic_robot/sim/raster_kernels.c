/* Stage 2.0.1's occupancy raster (sim/raster.py loads this file through sim/raster_native.py).
 *
 * Stage keeps every model's outline in one matrix of square cells `res` wide (matrix.c), and
 * both its collision test and its range sensors walk lines through that matrix cell by cell
 * (raytrace.c itl_first_matching). The functions below follow those two walks on a flat grid:
 *
 *  - rs_render_line: stg_matrix_lines. From the line's first point, mark the cell holding the
 *    current point, then jump to where the line leaves that cell (through the top or bottom
 *    edge, else a side; a step left or down lands 1e-5 m past the edge, a horizontal or
 *    vertical line's 1e-3 m), while the current point is at least one cell from the line's
 *    end along x or along y. So a line's last cell or two are left to the next edge of its
 *    polygon (which starts there).
 *  - rs_trace: itl_first_matching. From the origin, test the cell holding the current point
 *    (a hit ends the walk: the range is the distance walked so far, the entry of that cell),
 *    then jump to where the ray leaves it, while the distance walked is below the ray's length.
 *    Free cells may be crossed in one jump: `dist` holds each cell's Chebyshev distance (in
 *    cells) to the nearest marked cell, so from a cell whose distance is d >= 2 every cell of
 *    the square of half-size d - 1 around it is free and the walk jumps to the point where the
 *    ray leaves that square: the same cells are tested further on, and the same range found.
 *
 * Stage compares coordinates after rounding them to 1e-5 m (stage.h PRECISION, the GT / LT /
 * GTE / EQ macros); so do these functions. The grid covers cells [i0, i0 + nx) x [j0, j0 + ny)
 * of the plane (cell (i, j) spans [i res, (i + 1) res) x [j res, (j + 1) res), the alignment of
 * Stage's quadtree, whose root is centred on the origin); a point outside it ends a walk as
 * Stage's "outside the root" does.
 */

#include <limits.h>
#include <math.h>
#include <stdint.h>

#define PRECISION 100000.0
#define PI 3.141592653589793

struct grid {
    uint8_t *occ;    /* ny x nx, 1 = an obstacle's outline passes through the cell */
    int32_t *dist;   /* ny x nx, Chebyshev distance in cells to the nearest marked cell */
    int64_t nx, ny;  /* cells */
    int64_t i0, j0;  /* index of the grid's first column / row */
    double res;      /* m per cell */
};

static long q(double v) { return isfinite(v) ? lrint(v * PRECISION) : (v > 0 ? LONG_MAX : LONG_MIN); }
static int eq(double a, double b) { return q(a) == q(b); }
static int lt(double a, double b) { return q(a) < q(b); }
static int gt(double a, double b) { return q(a) > q(b); }
static int gte(double a, double b) { return q(a) >= q(b); }

/* The cell holding (x, y) as Stage finds it (bounds compared at PRECISION); 0 when outside. */
static int locate(const struct grid *g, double x, double y, int64_t *ci, int64_t *cj) {
    long r = lrint(g->res * PRECISION);
    long X = q(x), Y = q(y);
    long i = X >= 0 ? X / r : -((-X + r - 1) / r);
    long j = Y >= 0 ? Y / r : -((-Y + r - 1) / r);
    i -= g->i0;
    j -= g->j0;
    if (i < 0 || j < 0 || i >= g->nx || j >= g->ny) return 0;
    *ci = i;
    *cj = j;
    return 1;
}

static void bounds(const struct grid *g, int64_t i, int64_t j, double *xmin, double *xmax,
                   double *ymin, double *ymax) {
    *xmin = (double)(i + g->i0) * g->res;
    *xmax = (double)(i + g->i0 + 1) * g->res;
    *ymin = (double)(j + g->j0) * g->res;
    *ymax = (double)(j + g->j0 + 1) * g->res;
}

/* Marks the cells of one line; returns how many cells were marked (with repeats). */
int64_t rs_render_line(struct grid *g, double x1, double y1, double x2, double y2) {
    double theta = atan2(y2 - y1, x2 - x1);
    double m = tan(theta);
    double res = g->res;
    int64_t marked = 0, guard = 0;
    int64_t limit = 4 * (int64_t)((fabs(x2 - x1) + fabs(y2 - y1)) / res) + 16;
    while ((gte(fabs(x2 - x1), res) || gte(fabs(y2 - y1), res)) && guard++ < limit) {
        int64_t i, j;
        if (!locate(g, x1, y1, &i, &j)) break;
        g->occ[j * g->nx + i] = 1;
        marked++;
        double xmin, xmax, ymin, ymax;
        bounds(g, i, j, &xmin, &xmax, &ymin, &ymax);
        if (eq(y1, y2)) {            /* horizontal */
            x1 = gt(x1, x2) ? xmin - 0.001 : xmax;
        } else if (eq(x1, x2)) {     /* vertical */
            y1 = gt(y1, y2) ? ymin - 0.001 : ymax;
        } else {
            double c = y1 - m * x1;
            if (gt(theta, 0.0)) {    /* up: the top edge, else a side */
                y1 = ymax;
                x1 = (y1 - c) / m;
                if (!(gte(x1, xmin) && lt(x1, xmax))) {
                    x1 = gt(theta, PI / 2.0) ? xmin - 0.00001 : xmax;
                    y1 = m * x1 + c;
                }
            } else {                 /* down: the bottom edge, else a side */
                y1 = ymin - 0.00001;
                x1 = (y1 - c) / m;
                if (!(gte(x1, xmin) && lt(x1, xmax))) {
                    x1 = theta < -PI / 2.0 ? xmin - 0.00001 : xmax;
                    y1 = m * x1 + c;
                }
            }
        }
    }
    return marked;
}

/* The exit parameter of the ray (x, y) + t (ca, sa) from the box [x0, x1) x [y0, y1). */
static double box_exit(double x, double y, double ca, double sa, double x0, double x1,
                       double y0, double y1) {
    double tx = ca > 0 ? (x1 - x) / ca : (ca < 0 ? (x0 - x) / ca : INFINITY);
    double ty = sa > 0 ? (y1 - y) / sa : (sa < 0 ? (y0 - y) / sa : INFINITY);
    return tx < ty ? tx : ty;
}

/* itl_first_matching along bearing a from (x, y) for up to max_range m. Returns 1 on a hit
 * (*range = the distance walked to the marked cell), else 0 (*range = max_range). `skip`
 * allows the jumps across free squares. */
static int trace(const struct grid *g, double x, double y, double a, double max_range,
                 int skip, double *range) {
    a = atan2(sin(a), cos(a));  /* NORMALIZE */
    double ca = cos(a), sa = sin(a), tana = tan(a);
    double walked = 0.0, res = g->res;
    int64_t guard = 0, limit = 4 * (int64_t)(max_range / res) + 64;
    while (lt(walked, max_range) && guard++ < limit) {
        int64_t i, j;
        if (!locate(g, x, y, &i, &j)) break;
        int64_t k = j * g->nx + i;
        if (g->occ[k]) {
            *range = walked;
            return 1;
        }
        double xmin, xmax, ymin, ymax;
        bounds(g, i, j, &xmin, &xmax, &ymin, &ymax);
        int32_t d = g->dist[k];
        if (skip && d >= 2) {        /* every cell within d - 1 of this one is free */
            double h = (double)(d - 1) * res;
            double t = box_exit(x, y, ca, sa, xmin - h, xmax + h, ymin - h, ymax + h);
            if (t > res) {
                t -= 0.5 * res;      /* stay inside the free square; literal steps go on */
                x += t * ca;
                y += t * sa;
                walked += t;
                continue;
            }
        }
        double c = y - tana * x, xl, yl;
        if (gt(a, 0.0)) {
            yl = ymax;
            xl = (yl - c) / tana;
            if (!(gte(xl, xmin) && lt(xl, xmax))) {
                xl = gt(a, PI / 2.0) ? xmin - 0.00001 : xmax;
                yl = tana * xl + c;
            }
        } else {
            yl = ymin;
            xl = (yl - c) / tana;
            if (!(gte(xl, xmin) && lt(xl, xmax))) {
                xl = lt(a, -PI / 2.0) ? xmin - 0.00001 : xmax;
                yl = tana * xl + c;
            } else {
                yl -= 0.00001;
            }
        }
        walked += hypot(yl - y, xl - x);
        x = xl;
        y = yl;
    }
    *range = max_range;
    return 0;
}

/* Ranges of n rays (origin ox[k], oy[k], bearing ang[k], length lim[k]); no hit -> INFINITY. */
void rs_ranges(const struct grid *g, const double *ox, const double *oy, const double *ang,
               const double *lim, int64_t n, double *out) {
    for (int64_t k = 0; k < n; k++) {
        double r;
        out[k] = trace(g, ox[k], oy[k], ang[k], lim[k], 1, &r) ? r : INFINITY;
    }
}

/* A laser scan from one origin: bearings start + t step, t < n. */
void rs_scan(const struct grid *g, double ox, double oy, double start, double step, int64_t n,
             double max_range, double *out) {
    for (int64_t t = 0; t < n; t++) {
        double r;
        out[t] = trace(g, ox, oy, start + step * (double)t, max_range, 1, &r) ? r : INFINITY;
    }
}

/* stg_model_test_collision: does any edge of the body (foot: n points, body frame) at pose
 * (x, y, a) walk through a marked cell? Each edge is walked from its first point to its
 * second (PointToPoint), every cell on the way tested, literally (no jumps). */
int rs_body_hits(const struct grid *g, const double *fx, const double *fy, int64_t n,
                 double x, double y, double a) {
    double c = cos(a), s = sin(a);
    for (int64_t p = 0; p < n; p++) {
        int64_t p2 = (p + 1) % n;
        double x1 = x + fx[p] * c - fy[p] * s, y1 = y + fx[p] * s + fy[p] * c;
        double x2 = x + fx[p2] * c - fy[p2] * s, y2 = y + fx[p2] * s + fy[p2] * c;
        double r;
        if (trace(g, x1, y1, atan2(y2 - y1, x2 - x1), hypot(x2 - x1, y2 - y1), 0, &r))
            return 1;
    }
    return 0;
}

/* One update of Stage 2.0.1's position model (model.c stg_model_update_pose) at velocity
 * (v, w) for dt: an Euler step from pose[] (heading before the step); if the body there
 * touches a marked cell, back to the old pose and steps of dt / 5 (a do-while with no step
 * limit, here at most max_creep) until one collides, the last free pose kept. Returns 1 when
 * the move was refused (stall), else 0; pose[] is updated in place. */
int rs_update(const struct grid *g, const double *fx, const double *fy, int64_t n,
              double *pose, double v, double w, double dt, int64_t max_creep) {
    double x = pose[0], y = pose[1], a = pose[2];
    double nx = x + v * cos(a) * dt, ny = y + v * sin(a) * dt, na = a + w * dt;
    if (!rs_body_hits(g, fx, fy, n, nx, ny, na)) {
        pose[0] = nx; pose[1] = ny; pose[2] = na;
        return 0;
    }
    double sub = 0.2 * dt;
    for (int64_t k = 0; k < max_creep; k++) {
        nx = x + v * cos(a) * sub;
        ny = y + v * sin(a) * sub;
        na = a + w * sub;
        if (rs_body_hits(g, fx, fy, n, nx, ny, na)) break;
        x = nx; y = ny; a = na;
    }
    pose[0] = x; pose[1] = y; pose[2] = a;
    return 1;
}

/* Chebyshev distance (cells) of every cell to the nearest marked one: two raster passes. */
void rs_distance(struct grid *g) {
    int64_t nx = g->nx, ny = g->ny;
    int32_t far = (int32_t)(nx + ny + 1);
    int32_t *d = g->dist;
    for (int64_t k = 0; k < nx * ny; k++) d[k] = g->occ[k] ? 0 : far;
    for (int64_t j = 0; j < ny; j++)
        for (int64_t i = 0; i < nx; i++) {
            int32_t *c = &d[j * nx + i], best = *c;
            if (i > 0 && c[-1] + 1 < best) best = c[-1] + 1;
            if (j > 0) {
                const int32_t *u = &d[(j - 1) * nx + i];
                if (u[0] + 1 < best) best = u[0] + 1;
                if (i > 0 && u[-1] + 1 < best) best = u[-1] + 1;
                if (i + 1 < nx && u[1] + 1 < best) best = u[1] + 1;
            }
            *c = best;
        }
    for (int64_t j = ny - 1; j >= 0; j--)
        for (int64_t i = nx - 1; i >= 0; i--) {
            int32_t *c = &d[j * nx + i], best = *c;
            if (i + 1 < nx && c[1] + 1 < best) best = c[1] + 1;
            if (j + 1 < ny) {
                const int32_t *u = &d[(j + 1) * nx + i];
                if (u[0] + 1 < best) best = u[0] + 1;
                if (i > 0 && u[-1] + 1 < best) best = u[-1] + 1;
                if (i + 1 < nx && u[1] + 1 < best) best = u[1] + 1;
            }
            *c = best;
        }
}

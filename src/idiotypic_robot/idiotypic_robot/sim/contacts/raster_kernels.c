/* Stage 2.0.1's occupancy raster (sim/contacts/raster.py loads this file through
 * sim/contacts/raster_native.py).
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
 *  - trace: itl_first_matching, for the collision test (rs_body_hits, rs_update). From an
 *    edge's first point, test the cell holding the current point (a hit ends the walk), then
 *    jump to where the edge leaves it, while the distance walked is below the edge's length.
 *  - ray_move: the same walk for the laser and the sonars (rs_scan, rs_ranges), stepped as a
 *    grid traversal and jumping across squares of free cells (see there); the range is the
 *    distance to the entry of the first marked cell.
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
#define DIST_MAX 255

struct grid {
    uint8_t *occ;    /* ny x nx, 1 = an obstacle's outline passes through the cell */
    uint8_t *dist;   /* ny x nx, Chebyshev distance in cells to the nearest marked cell,
                        at most DIST_MAX (0: the cell is marked) */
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

/* itl_first_matching along bearing a from (x, y) for up to max_range m, literally (the
 * collision test's walk). Returns 1 on a hit (*range = the distance walked to the marked
 * cell), else 0 (*range = max_range). */
static int trace(const struct grid *g, double x, double y, double a, double max_range,
                 double *range) {
    a = atan2(sin(a), cos(a));  /* NORMALIZE */
    double tana = tan(a);
    double walked = 0.0, res = g->res;
    int64_t guard = 0, limit = 4 * (int64_t)(max_range / res) + 64;
    while (lt(walked, max_range) && guard++ < limit) {
        int64_t i, j;
        if (!locate(g, x, y, &i, &j)) break;
        if (g->dist[j * g->nx + i] == 0) {  /* marked (dist is 0 exactly there) */
            *range = walked;
            return 1;
        }
        double xmin, xmax, ymin, ymax;
        bounds(g, i, j, &xmin, &xmax, &ymin, &ymax);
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

/* The range sensors' walk: the same cells as trace() in the same order, stepped as a grid
 * traversal (the next cell is the one whose boundary the ray meets first); the range is the
 * distance along the ray to where it enters the first marked cell, computed from that cell's
 * boundary (so it does not depend on how the walk got there). (Stage's walk also drifts
 * 1e-5 m down at each downward cell crossing; that is left out: ranges differ from it by under
 * 1e-5 m a crossing.) From a cell whose Chebyshev distance to the nearest marked cell is
 * d >= 3, every cell within d - 1 of it is free, so the walk jumps to just before the ray
 * leaves that square. A walk is a chain of dependent steps; RAY_LANES rays are walked
 * side by side so that the processor overlaps their steps. Units inside: cells. */
#define RAY_LANES 2

struct ray {
    double X, Y;       /* origin, cells from the grid's lower-left corner */
    double rx, ry;     /* the same in m */
    double lim;        /* max range, cells */
    double ca, sa, ica, isa, dx, dy;
    double t, tx, ty;  /* where the walk is, and where it meets the next x / y boundary */
    int64_t i, j, si, sj, out;
    int axis;          /* the boundary crossed last: 0 x, 1 y, -1 none yet */
};

static void ray_start(struct ray *R, const struct grid *g, double ox, double oy, double c,
                      double s, double max_range, int64_t i, int64_t j, int64_t out) {
    double res = g->res;
    R->rx = ox - (double)g->i0 * res;
    R->ry = oy - (double)g->j0 * res;
    R->X = R->rx / res;
    R->Y = R->ry / res;
    R->lim = max_range / res;
    R->ca = c;
    R->sa = s;
    R->si = c > 0 ? 1 : (c < 0 ? -1 : 0);
    R->sj = s > 0 ? 1 : (s < 0 ? -1 : 0);
    R->ica = R->si ? 1.0 / c : 0.0;
    R->isa = R->sj ? 1.0 / s : 0.0;
    R->dx = R->si ? fabs(R->ica) : INFINITY;
    R->dy = R->sj ? fabs(R->isa) : INFINITY;
    R->i = i;
    R->j = j;
    R->t = 0.0;
    R->axis = -1;
    R->out = out;
    R->tx = R->si ? ((double)(i + (R->si > 0)) - R->X) * R->ica : INFINITY;
    R->ty = R->sj ? ((double)(j + (R->sj > 0)) - R->Y) * R->isa : INFINITY;
}

/* One move of a walk: 1 while it goes on; 0 when it is over, *range set (INFINITY: nothing
 * within the max range, or the ray left the grid). */
static inline int ray_move(const struct grid *g, struct ray *R, double *range) {
    int64_t nx = g->nx, ny = g->ny;
    if (!(R->t < R->lim)) {
        *range = INFINITY;
        return 0;
    }
    int d = g->dist[R->j * nx + R->i];
    if (d == 0) {  /* a marked cell: the range to its entry boundary */
        double res = g->res;
        if (R->axis < 0) *range = 0.0;
        else if (R->axis == 0) *range = ((double)(R->i + (R->si < 0)) * res - R->rx) / R->ca;
        else *range = ((double)(R->j + (R->sj < 0)) * res - R->ry) / R->sa;
        return 0;
    }
    if (d >= 3) {  /* jump across the free square of half-size d - 1 */
        double h = (double)(d - 1);
        double ex = R->si ? ((double)R->i + (R->si > 0 ? 1.0 + h : -h) - R->X) * R->ica : INFINITY;
        double ey = R->sj ? ((double)R->j + (R->sj > 0 ? 1.0 + h : -h) - R->Y) * R->isa : INFINITY;
        double te = (ex < ey ? ex : ey) - 1e-6;  /* just inside the square */
        if (te > R->t + 1.0) {
            if (te >= R->lim) {
                *range = INFINITY;
                return 0;
            }
            double px = R->X + te * R->ca, py = R->Y + te * R->sa;
            if (px < 0.0 || py < 0.0) {
                *range = INFINITY;
                return 0;
            }
            int64_t i = (int64_t)px, j = (int64_t)py;  /* floor: px, py >= 0 */
            if (i >= nx || j >= ny) {
                *range = INFINITY;
                return 0;
            }
            R->i = i;
            R->j = j;
            R->t = te;
            R->tx = R->si ? ((double)(i + (R->si > 0)) - R->X) * R->ica : INFINITY;
            R->ty = R->sj ? ((double)(j + (R->sj > 0)) - R->Y) * R->isa : INFINITY;
            return 1;
        }
    }
    if (R->tx <= R->ty) {
        R->t = R->tx;
        R->tx += R->dx;
        R->i += R->si;
        R->axis = 0;
        if (R->i < 0 || R->i >= nx) {
            *range = INFINITY;
            return 0;
        }
    } else {
        R->t = R->ty;
        R->ty += R->dy;
        R->j += R->sj;
        R->axis = 1;
        if (R->j < 0 || R->j >= ny) {
            *range = INFINITY;
            return 0;
        }
    }
    return 1;
}

/* The n rays that `next` gives (it starts ray k in *R, or returns 0 when none is left),
 * walked RAY_LANES at a time; each range goes to out[R->out]. */
typedef int (*ray_source)(void *ctx, const struct grid *g, int64_t k, struct ray *R);

static void walk_rays(const struct grid *g, int64_t n, ray_source next, void *ctx, double *out) {
    struct ray lanes[RAY_LANES];
    int live[RAY_LANES];
    int64_t k = 0;
    int alive = 0;
    for (int l = 0; l < RAY_LANES; l++) {
        live[l] = 0;
        while (k < n && !live[l]) live[l] = next(ctx, g, k++, &lanes[l]);
        alive += live[l];
    }
    while (alive) {
        for (int l = 0; l < RAY_LANES; l++) {
            double r;
            if (!live[l] || ray_move(g, &lanes[l], &r)) continue;
            out[lanes[l].out] = r;
            live[l] = 0;
            while (k < n && !live[l]) live[l] = next(ctx, g, k++, &lanes[l]);
            if (!live[l]) alive--;
        }
    }
}

struct fan {  /* rs_ranges' rays */
    const double *ox, *oy, *ang, *lim;
    double *out;
};

static int fan_ray(void *ctx, const struct grid *g, int64_t k, struct ray *R) {
    struct fan *f = ctx;
    int64_t i, j;
    if (!locate(g, f->ox[k], f->oy[k], &i, &j)) {
        f->out[k] = INFINITY;
        return 0;
    }
    ray_start(R, g, f->ox[k], f->oy[k], cos(f->ang[k]), sin(f->ang[k]), f->lim[k], i, j, k);
    return 1;
}

/* Ranges of n rays (origin ox[k], oy[k], bearing ang[k], length lim[k]); no hit -> INFINITY. */
void rs_ranges(const struct grid *g, const double *ox, const double *oy, const double *ang,
               const double *lim, int64_t n, double *out) {
    struct fan f = {ox, oy, ang, lim, out};
    walk_rays(g, n, fan_ray, &f, out);
}

struct sweep {  /* rs_scan's rays: one origin, bearings turned by step */
    double ox, oy, c, s, cs, ss, max_range;
    int64_t i, j;
};

static int sweep_ray(void *ctx, const struct grid *g, int64_t k, struct ray *R) {
    struct sweep *w = ctx;
    ray_start(R, g, w->ox, w->oy, w->c, w->s, w->max_range, w->i, w->j, k);
    double c2 = w->c * w->cs - w->s * w->ss;
    w->s = w->s * w->cs + w->c * w->ss;
    w->c = c2;
    return 1;
}

/* A laser scan from one origin: bearings start + t step, t < n (their cosines and sines by
 * turning the previous bearing's through step). */
void rs_scan(const struct grid *g, double ox, double oy, double start, double step, int64_t n,
             double max_range, double *out) {
    int64_t i, j;
    if (!locate(g, ox, oy, &i, &j)) {
        for (int64_t t = 0; t < n; t++) out[t] = INFINITY;
        return;
    }
    struct sweep w = {ox, oy, cos(start), sin(start), cos(step), sin(step), max_range, i, j};
    walk_rays(g, n, sweep_ray, &w, out);
}

/* A body: its outline (n points in the body frame) and the largest distance of a point of it
 * from the body's origin. */
struct body {
    const double *fx, *fy;
    int64_t n;
    double reach;
};

/* stg_model_test_collision: does any edge of the body at pose (x, y, a) walk through a marked
 * cell? Each edge is walked from its first point to its second (PointToPoint), every cell on
 * the way tested, literally. The walks stay within reach + 1e-5 m of (x, y), so when every
 * cell within reach / res + 2 cells of the one holding (x, y) is free (the distance field
 * says so) no walk can hit and none is made: the same answer, sooner. */
int rs_body_hits(const struct grid *g, const struct body *b, double x, double y, double a) {
    int64_t ci = (int64_t)floor(x / g->res) - g->i0, cj = (int64_t)floor(y / g->res) - g->j0;
    if (ci >= 0 && cj >= 0 && ci < g->nx && cj < g->ny
        && (double)g->dist[cj * g->nx + ci] > b->reach / g->res + 2.0)
        return 0;
    double c = cos(a), s = sin(a);
    const double *fx = b->fx, *fy = b->fy;
    for (int64_t p = 0; p < b->n; p++) {
        int64_t p2 = (p + 1) % b->n;
        double x1 = x + fx[p] * c - fy[p] * s, y1 = y + fx[p] * s + fy[p] * c;
        double x2 = x + fx[p2] * c - fy[p2] * s, y2 = y + fx[p2] * s + fy[p2] * c;
        double r;
        if (trace(g, x1, y1, atan2(y2 - y1, x2 - x1), hypot(x2 - x1, y2 - y1), &r))
            return 1;
    }
    return 0;
}

/* One update of Stage 2.0.1's position model (model.c stg_model_update_pose). st holds
 * x, y, a, v, w, dt, max_creep, refused: an Euler step from (x, y, a) (heading before the
 * step) at velocity (v, w) for dt; if the body there hits, back to the old pose and steps of
 * dt / 5 (a do-while with no step limit in Stage; here at most max_creep) until one hits, the
 * last free pose kept. st's pose is updated in place and refused set to 1 (stall) or 0. */
void rs_update(const struct grid *g, const struct body *b, double *st) {
    double x = st[0], y = st[1], a = st[2], v = st[3], w = st[4], dt = st[5];
    int64_t max_creep = (int64_t)st[6];
    double nx = x + v * cos(a) * dt, ny = y + v * sin(a) * dt, na = a + w * dt;
    if (!rs_body_hits(g, b, nx, ny, na)) {
        st[0] = nx; st[1] = ny; st[2] = na; st[7] = 0.0;
        return;
    }
    double sub = 0.2 * dt;
    for (int64_t k = 0; k < max_creep; k++) {
        nx = x + v * cos(a) * sub;
        ny = y + v * sin(a) * sub;
        na = a + w * sub;
        if (rs_body_hits(g, b, nx, ny, na)) break;
        x = nx; y = ny; a = na;
    }
    st[0] = x; st[1] = y; st[2] = a; st[7] = 1.0;
}

/* Chebyshev distance (cells, at most DIST_MAX) of every cell to the nearest marked one: two
 * raster passes. */
void rs_distance(struct grid *g) {
    int64_t nx = g->nx, ny = g->ny;
    uint8_t *d = g->dist;
    for (int64_t k = 0; k < nx * ny; k++) d[k] = g->occ[k] ? 0 : DIST_MAX;
#define RELAX(V) do { int v_ = (V) + 1; if (v_ < best) best = v_; } while (0)
    for (int64_t j = 0; j < ny; j++)
        for (int64_t i = 0; i < nx; i++) {
            uint8_t *c = &d[j * nx + i];
            int best = *c;
            if (i > 0) RELAX(c[-1]);
            if (j > 0) {
                const uint8_t *u = &d[(j - 1) * nx + i];
                RELAX(u[0]);
                if (i > 0) RELAX(u[-1]);
                if (i + 1 < nx) RELAX(u[1]);
            }
            *c = (uint8_t)best;
        }
    for (int64_t j = ny - 1; j >= 0; j--)
        for (int64_t i = nx - 1; i >= 0; i--) {
            uint8_t *c = &d[j * nx + i];
            int best = *c;
            if (i + 1 < nx) RELAX(c[1]);
            if (j + 1 < ny) {
                const uint8_t *u = &d[(j + 1) * nx + i];
                RELAX(u[0]);
                if (i > 0) RELAX(u[-1]);
                if (i + 1 < nx) RELAX(u[1]);
            }
            *c = (uint8_t)best;
        }
#undef RELAX
}

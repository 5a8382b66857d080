/* The load solve in C: the depth z of the tire bottom at which the vertical force carries the load, by the
 * secant method on log(Fz) against log(z - rut surface), started from the guess (the last step's depth) or from
 * Bekker's closed-form rigid-wheel sinkage (ref. 8.1, z_0 = [3 W / ((3 - n) b k sqrt(D))]^(2/(2n+1)), which has
 * W ~ z^(n + 1/2)), with n + 1/2 as the first slope. Fz grows about as a power of the depth (the pressure law p = k z^n over a contact
 * length ~ sqrt(z)), so on these axes the residual is nearly straight and the secant converges in four or five
 * evaluations (it stops where the next correction would be below the tolerance, 1e-10 of the depth), where the
 * secant on z from a guess took seven and the bracket and Brent's method twelve or more.
 *
 * Compiled into the same library as contact_kernel.c (native.py); it calls that file's height_kernel for each
 * depth and its load_kernel (the secant on z, then the bracket and Brent's method) where this solve gives up (a
 * step beyond the bounds, a force that is not positive, no convergence in 20 steps), so every load the old solve
 * carried is still carried and every failure is still named by steady.py. SteadyTire.solve_load with native=False
 * is the same sequence in Python (``_power_secant``), the reference of tests/test_contact_kernel.py.
 */
#include <math.h>

/* the layout of contact_kernel.c this file was written for: native.py refuses the library when
 * load_solve_layout() differs from contact_kernel.c's own counts (contact_kernel_model_count, _pose_count,
 * _io_out), so a change there cannot pass silently */
enum { M_R = 0, M_B = 1, M_MAX_SINKAGE_RADII = 21, M_COUNT = 22 };
enum { O_FZ = 2, O_POSE_COUNT = 19 };
enum { IO_OUT = 16 };

int load_solve_layout(int which) { return which == 0 ? M_COUNT : which == 1 ? O_POSE_COUNT : IO_OUT; }

int height_kernel(const double *model, const double *u, const double *w_half, int nodes, const double *law,
                  double hub, double s, double q, double p_i, double load_hint, double *out);
int load_kernel(const double *model, const double *u, const double *w_half, int nodes, const double *law,
                double s, double q, double p_i, double load, double surface, double guess, double *out);

/* Bekker's static sinkage (ref. 8.1) below the rut surface for the load (law: k, n, ...); NaN where it has none */
static double bekker_depth(const double *model, const double *law, double load)
{
    double k = law[0], n = law[1];
    if (!(n > 0.0 && n < 3.0 && k > 0.0))
        return NAN;
    return pow(3.0 * load / ((3.0 - n) * k * model[M_B] * sqrt(2.0 * model[M_R])), 2.0 / (2.0 * n + 1.0));
}

/* The power-law secant: 0 with out at the root, 1 where it gives up (out then undefined). */
static int power_secant(const double *model, const double *u, const double *w_half, int nodes, const double *law,
                        double s, double q, double p_i, double load, double surface, double z0, double *out)
{
    const double R = model[M_R], z_max = surface + model[M_MAX_SINKAGE_RADII] * R, target = log(load);
    if (!(surface < z0 && z0 < z_max))
        return 1;
    if (height_kernel(model, u, w_half, nodes, law, R - z0, s, q, p_i, load, out) != 0 || !(out[O_FZ] > 0.0))
        return 1;
    double x0 = log(z0 - surface), y0 = log(out[O_FZ]) - target, slope = law[1] + 0.5;
    for (int i = 0; i < 20; i++) {
        if (!(slope > 0.0 && isfinite(slope)))
            return 1;
        double x1 = x0 - y0 / slope, z1 = surface + exp(x1);
        if (!(surface < z1 && z1 <= z_max))
            return 1;
        if (height_kernel(model, u, w_half, nodes, law, R - z1, s, q, p_i, load, out) != 0 || !(out[O_FZ] > 0.0))
            return 1;
        if (fabs(z1 - z0) <= 1e-10 * (z1 > 1e-3 ? z1 : 1e-3) && fabs(out[O_FZ] - load) <= 1e-6 * (load > 1.0 ? load : 1.0))
            return 0;
        double y1 = log(out[O_FZ]) - target;
        if (x1 == x0)
            return 1;
        slope = (y1 - y0) / (x1 - x0);
        /* the correction the next step would make is below the tolerance: z1 is the root to it, within 1e-10 */
        double z2 = surface + exp(x1 - y1 / slope);
        if (slope > 0.0 && fabs(z2 - z1) <= 1e-10 * (z1 > 1e-3 ? z1 : 1e-3)
            && fabs(out[O_FZ] - load) <= 1e-6 * (load > 1.0 ? load : 1.0))
            return 0;
        x0 = x1, y0 = y1, z0 = z1;
    }
    return 1;
}

/* SteadyTire.solve_load for load > 0: the power-law secant from the guess (NaN: Bekker's depth), else
 * load_kernel. out: O_POSE_COUNT values. */
int load_solve(const double *model, const double *u, const double *w_half, int nodes, const double *law, double s,
               double q, double p_i, double load, double surface, double guess, double *out)
{
    double z0 = isnan(guess) ? surface + bekker_depth(model, law, load) : guess;
    if (!isnan(z0) && power_secant(model, u, w_half, nodes, law, s, q, p_i, load, surface, z0, out) == 0)
        return 0;
    return load_kernel(model, u, w_half, nodes, law, s, q, p_i, load, surface, guess, out);
}

/* contact_kernel.c's one-buffer call (ctx, io) for load_solve; io: law (6), s, q, p_i, load, rut surface, guess */
int load_solve_call(const double *ctx, double *io)
{
    int nodes = (int)ctx[M_COUNT];
    return load_solve(ctx, ctx + M_COUNT + 1, ctx + M_COUNT + 1 + nodes, nodes, io, io[6], io[7], io[8], io[9],
                      io[10], io[11], io + IO_OUT);
}

/* contact_kernel.c's batch_kernel with load_solve for the load pose (batch.py) */
void batch_solve_kernel(const double *model, const double *u, const double *w_half, int nodes, int by_load,
                        long count, const double *laws, const double *s, const double *q, const double *p_i,
                        const double *pose, const double *surface, double *out, int *status)
{
    for (long i = 0; i < count; i++) {
        double *point_out = out + O_POSE_COUNT * i;
        const double *law = laws + 6 * i;
        status[i] = by_load ? load_solve(model, u, w_half, nodes, law, s[i], q[i], p_i[i], pose[i], surface[i], NAN,
                                         point_out)
                            : height_kernel(model, u, w_half, nodes, law, pose[i], s[i], q[i], p_i[i], NAN, point_out);
    }
}

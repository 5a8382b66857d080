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
enum { O_GROSS, O_COMPACTION, O_FZ, O_TORQUE, O_FYS, O_MX, O_MZ, O_FYB, O_BULL_MX, O_BULL_MZ, O_MAX_DEPTH,
       O_SIGMA_PEAK, O_THETA_R, O_THETA_M, O_X_R, O_X_F, O_HUB, O_DEFLECTION, O_THETA_F, O_POSE_COUNT };
enum { IO_OUT = 16 };
/* the fields of contact.py's ContactState, in its order (native.STATE_FIELDS names them; steady.py uses the
 * state calls only where ContactState has exactly these) */
enum { S_FX, S_FY, S_FZ, S_MX, S_MY, S_MZ, S_SINKAGE, S_ENTRY_ANGLE, S_EXIT_ANGLE, S_MAX_STRESS_ANGLE,
       S_MAX_NORMAL_STRESS, S_CONTACT_LENGTH, S_DEFLECTION, S_ROLLING_RADIUS, S_FLEXIBLE, S_GROSS_TRACTION,
       S_COMPACTION_RESISTANCE, S_LATERAL_SHEAR_FORCE, S_BULLDOZING_FORCE, S_BULLDOZING_MX, S_BULLDOZING_MZ,
       S_DRIVING_TORQUE, S_SLIP_RATIO, S_SLIP_ANGLE, S_EXPONENT, S_RUT_SURFACE, S_LATERAL_DEFLECTION,
       S_PATCH_CENTRE_X, S_SECTION_FLAT_WIDTH, S_COUNT };

int load_solve_layout(int which)
{
    return which == 0 ? M_COUNT : which == 1 ? O_POSE_COUNT : which == 2 ? IO_OUT : S_COUNT;
}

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

/* ContactState's fields (S_*) of a pose's outputs v: ContactModel._state with contact.py's contact_fields where
 * the tire touches the soil, ContactModel._airborne where it does not (theta_f <= 0). The same operations in the
 * same order as the Python (no fused multiply-add: native.py's CFLAGS), so the fields are bit-identical to it
 * (tests/test_contact_kernel.py compares them with the Python construction from the same outputs); building
 * the state in C saves about 2 us of Python per evaluation. flexible is written 0/1 and section_flat_width 0:
 * steady.py sets the bool and the Rotta section (cross_section.py). */
static void pose_state(double R, double lateral_compliance, const double *law, double s, double slip_angle,
                       const double *v, double *st)
{
    double hub = v[O_HUB], deflection = v[O_DEFLECTION], theta_f = v[O_THETA_F];
    s = -1.0 > s ? -1.0 : s; /* Python's min(max(s, -1.0), 1.0) */
    s = 1.0 < s ? 1.0 : s;
    for (int i = 0; i < S_COUNT; i++)
        st[i] = 0.0;
    st[S_DEFLECTION] = deflection;
    st[S_ROLLING_RADIUS] = R - deflection;
    st[S_FLEXIBLE] = deflection > 0.0 ? 1.0 : 0.0;
    st[S_SLIP_RATIO] = s;
    st[S_SLIP_ANGLE] = slip_angle;
    st[S_EXPONENT] = law[1];
    st[S_RUT_SURFACE] = law[3];
    if (theta_f <= 0.0) {
        double gap = R - deflection - hub;
        st[S_SINKAGE] = 0.0 > gap ? 0.0 : gap; /* Python's max(gap, 0.0) */
        return;
    }
    double lateral_offset = lateral_compliance * (v[O_FYS] + v[O_FYB]);
    double deepest = deflection > 0.0 ? v[O_MAX_DEPTH] : R;
    st[S_FX] = v[O_GROSS] - v[O_COMPACTION];
    st[S_FY] = v[O_FYS] + v[O_FYB];
    st[S_FZ] = v[O_FZ];
    st[S_MX] = (v[O_MX] + v[O_BULL_MX]) + lateral_offset * v[O_FZ];
    st[S_MY] = -v[O_TORQUE];
    st[S_MZ] = v[O_MZ] + v[O_BULL_MZ];
    st[S_SINKAGE] = deepest - hub;
    st[S_ENTRY_ANGLE] = theta_f;
    st[S_EXIT_ANGLE] = v[O_THETA_R];
    st[S_MAX_STRESS_ANGLE] = v[O_THETA_M];
    st[S_MAX_NORMAL_STRESS] = v[O_SIGMA_PEAK];
    st[S_CONTACT_LENGTH] = v[O_X_F] - v[O_X_R];
    st[S_GROSS_TRACTION] = v[O_GROSS];
    st[S_COMPACTION_RESISTANCE] = v[O_COMPACTION];
    st[S_LATERAL_SHEAR_FORCE] = v[O_FYS];
    st[S_BULLDOZING_FORCE] = v[O_FYB];
    st[S_BULLDOZING_MX] = v[O_BULL_MX];
    st[S_BULLDOZING_MZ] = v[O_BULL_MZ];
    st[S_DRIVING_TORQUE] = v[O_TORQUE];
    st[S_LATERAL_DEFLECTION] = lateral_offset;
    st[S_PATCH_CENTRE_X] = 0.5 * (v[O_X_F] + v[O_X_R]);
}

/* The state calls of steady.py: one call per evaluation, from a ctx that carries the lateral compliance after the
 * nodes and weights (native.state_context). io: law (6), s, q, p_i, slip angle, then the pose's own inputs; the
 * pose outputs from io[IO_OUT], the state fields after them. */
#define STATE_CTX ctx, ctx + M_COUNT + 1, ctx + M_COUNT + 1 + (int)ctx[M_COUNT], (int)ctx[M_COUNT]
#define STATE_COMPLIANCE ctx[M_COUNT + 1 + 2 * (int)ctx[M_COUNT]]

/* io[10]: hub height, io[11]: load hint (NaN: none) */
int height_state_call(const double *ctx, double *io)
{
    int status = height_kernel(STATE_CTX, io, io[10], io[6], io[7], io[8], io[11], io + IO_OUT);
    if (status == 0)
        pose_state(ctx[M_R], STATE_COMPLIANCE, io, io[6], io[9], io + IO_OUT, io + IO_OUT + O_POSE_COUNT);
    return status;
}

/* io[10]: load (> 0), io[11]: rut surface, io[12]: guess (NaN: none) */
int load_state_call(const double *ctx, double *io)
{
    int status = load_solve(STATE_CTX, io, io[6], io[7], io[8], io[10], io[11], io[12], io + IO_OUT);
    if (status == 0)
        pose_state(ctx[M_R], STATE_COMPLIANCE, io, io[6], io[9], io + IO_OUT, io + IO_OUT + O_POSE_COUNT);
    return status;
}

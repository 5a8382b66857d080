/* The load solve in C: the depth z of the tire bottom at which the vertical force carries the load, by the
 * secant method on log(Fz) against log(z - rut surface), started from the guess (the last step's depth) or from
 * Bekker's closed-form rigid-wheel sinkage (ref. 8.1, z_0 = [3 W / ((3 - n) b k sqrt(D))]^(2/(2n+1)), which has
 * W ~ z^(n + 1/2)), with n + 1/2 as the first slope. Fz grows about as a power of the depth (the pressure law
 * p = k z^n over a contact length ~ sqrt(z)), so on these axes the residual is nearly straight.
 *
 * Two levels, because the start is what costs: Bekker's depth is 3-40 % off the root (it has no shear, no exit
 * angle, no slip sinkage in its slope, which is 1.1-3.4 where n + 1/2 says 1.3-1.8), and the secant needs three or
 * four steps to close that. Those steps run on a coarse Gauss rule (4 nodes per region instead of 16, a quarter of
 * the cost) down to 1e-4 of the depth; its root lies 1e-5 to 5e-4 of the depth from the full rule's and its slope
 * 1-2 % from the full slope, so the full rule, started at the coarse root with the coarse slope, carries the load
 * to the tolerance (|Fz - load| <= 1e-6 max(load, 1 N)) at its second depth for rigid points (about 3 coarse and
 * 2 full evaluations, where the one-level secant took 5 full ones and the bracket with Brent's method 12 or more).
 * A deflected carcass puts the flat's edge inside the Gauss regions: there the coarse root is further off and the
 * full rule takes 3-5. The stop is the load balance alone (the one-level solve also asked its next correction to
 * be below 1e-10 of the depth, one evaluation more for a depth already balancing the load to 1e-6); the outputs
 * are then within about 1e-6 of the exact root (tests/test_contact_kernel.py: 2e-6 of the bracketed solve).
 *
 * Compiled into the same library as contact_kernel.c (native.py); it calls that file's height_kernel for each
 * depth (with the coarse nodes for the first level) and its load_kernel (the secant on z, then the bracket and
 * Brent's method) where this solve gives up (a step beyond the bounds, a force that is not positive, no
 * convergence in 20 steps of a level), so every load the old solve carried is still carried and every failure is
 * still named by steady.py. SteadyTire.solve_load with native=False is the same sequence in Python
 * (``_power_secant``, with a SteadyTire on the coarse rule), the reference of tests/test_contact_kernel.py.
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

/* the vertical force with the tire bottom at depth z (out: the pose), NaN where height_kernel fails */
static double force_at(const double *model, const double *u, const double *w_half, int nodes, const double *law,
                       double s, double q, double p_i, double load, double z, double *out)
{
    if (height_kernel(model, u, w_half, nodes, law, model[M_R] - z, s, q, p_i, load, out) != 0)
        return NAN;
    return out[O_FZ];
}

/* The coarse phase stops where its next correction is below this fraction of the depth: the coarse rule's root lies
 * 1e-5 to 5e-4 of the depth from the full rule's (4 against 16 nodes, rigid points of a traction map of the
 * contitrac tire in dry sand), so a tighter
 * coarse root would not start the full rule any closer. */
static const double COARSE_TOLERANCE = 1e-4;

/* The two-level power-law secant: 0 with out at the root, 1 where it gives up (out then undefined).
 * coarse: the coarse rule's node count, its nodes, its half weights (native.coarse_rule). */
static int power_secant(const double *model, const double *u, const double *w_half, int nodes, const double *coarse,
                        const double *law, double s, double q, double p_i, double load, double surface, double z0,
                        double *out)
{
    const double R = model[M_R], z_max = surface + model[M_MAX_SINKAGE_RADII] * R, target = log(load);
    const double tolerance = 1e-6 * (load > 1.0 ? load : 1.0);
    const int coarse_nodes = (int)coarse[0];
    const double *coarse_u = coarse + 1, *coarse_w = coarse + 1 + coarse_nodes;
    if (!(surface < z0 && z0 < z_max))
        return 1;
    /* the coarse rule's root, from z0 with Bekker's slope n + 1/2 */
    double f = force_at(model, coarse_u, coarse_w, coarse_nodes, law, s, q, p_i, load, z0, out);
    if (!(f > 0.0))
        return 1;
    double x0 = log(z0 - surface), y0 = log(f) - target, slope = law[1] + 0.5;
    int converged = 0;
    for (int i = 0; i < 20 && !converged; i++) {
        double x1 = x0 - y0 / slope, z1 = surface + exp(x1);
        if (!(surface < z1 && z1 <= z_max))
            return 1;
        f = force_at(model, coarse_u, coarse_w, coarse_nodes, law, s, q, p_i, load, z1, out);
        if (!(f > 0.0) || x1 == x0)
            return 1;
        double y1 = log(f) - target;
        slope = (y1 - y0) / (x1 - x0);
        if (!(slope > 0.0 && isfinite(slope)))
            return 1;
        converged = fabs(y1 / slope) <= COARSE_TOLERANCE;
        x0 = x1, y0 = y1;
    }
    if (!converged)
        return 1;
    /* the full rule from the coarse root with the coarse slope (1-2 % off it): done at the first depth whose force
     * carries the load to the tolerance, most often the second */
    double x = x0 - y0 / slope, x_last = 0.0, y_last = 0.0;
    for (int i = 0; i < 20; i++) {
        double z = surface + exp(x);
        if (!(surface < z && z <= z_max))
            return 1;
        f = force_at(model, u, w_half, nodes, law, s, q, p_i, load, z, out);
        if (!(f > 0.0))
            return 1;
        if (fabs(f - load) <= tolerance)
            return 0;
        double y = log(f) - target;
        if (i > 0) {
            if (x == x_last)
                return 1;
            slope = (y - y_last) / (x - x_last);
            if (!(slope > 0.0 && isfinite(slope)))
                return 1;
        }
        x_last = x, y_last = y;
        x = x - y / slope;
    }
    return 1;
}

/* SteadyTire.solve_load for load > 0: the two-level power-law secant from the guess (NaN: Bekker's depth), else
 * load_kernel. out: O_POSE_COUNT values. */
int load_solve(const double *model, const double *u, const double *w_half, int nodes, const double *coarse,
               const double *law, double s, double q, double p_i, double load, double surface, double guess,
               double *out)
{
    double z0 = isnan(guess) ? surface + bekker_depth(model, law, load) : guess;
    if (!isnan(z0) && power_secant(model, u, w_half, nodes, coarse, law, s, q, p_i, load, surface, z0, out) == 0)
        return 0;
    return load_kernel(model, u, w_half, nodes, law, s, q, p_i, load, surface, guess, out);
}

/* The ctx of SteadyTire's calls (native.state_context): the M_COUNT model constants, the node count, the nodes,
 * the half weights, the lateral compliance, then the coarse rule (count, nodes, half weights). */
#define STATE_CTX ctx, ctx + M_COUNT + 1, ctx + M_COUNT + 1 + (int)ctx[M_COUNT], (int)ctx[M_COUNT]
#define STATE_COMPLIANCE ctx[M_COUNT + 1 + 2 * (int)ctx[M_COUNT]]
#define STATE_COARSE (ctx + M_COUNT + 2 + 2 * (int)ctx[M_COUNT])

/* contact_kernel.c's one-buffer call (ctx, io) for load_solve; io: law (6), s, q, p_i, load, rut surface, guess */
int load_solve_call(const double *ctx, double *io)
{
    return load_solve(STATE_CTX, STATE_COARSE, io, io[6], io[7], io[8], io[9], io[10], io[11], io + IO_OUT);
}

/* contact_kernel.c's batch_kernel with load_solve for the load pose (batch.py) */
void batch_solve_kernel(const double *model, const double *u, const double *w_half, int nodes, const double *coarse,
                        int by_load, long count, const double *laws, const double *s, const double *q,
                        const double *p_i, const double *pose, const double *surface, double *out, int *status)
{
    for (long i = 0; i < count; i++) {
        double *point_out = out + O_POSE_COUNT * i;
        const double *law = laws + 6 * i;
        status[i] = by_load ? load_solve(model, u, w_half, nodes, coarse, law, s[i], q[i], p_i[i], pose[i], surface[i],
                                         NAN, point_out)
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

/* The state calls of steady.py: one call per evaluation, from the ctx above. io: law (6), s, q, p_i, slip angle,
 * then the pose's own inputs; the pose outputs from io[IO_OUT], the state fields after them. */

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
    int status = load_solve(STATE_CTX, STATE_COARSE, io, io[6], io[7], io[8], io[10], io[11], io[12], io + IO_OUT);
    if (status == 0)
        pose_state(ctx[M_R], STATE_COMPLIANCE, io, io[6], io[9], io + IO_OUT, io + IO_OUT + O_POSE_COUNT);
    return status;
}

/* The steady core in C: the Wong-Reece contact integral of contact.py (ContactModel.evaluate) on the 3 x nodes
 * Gauss-Legendre nodes, the flexible-tire fixed point of steady.py (solve_height) and its load solve (solve_load:
 * secant from a guess, else the bracket and Brent's method), for a pressure law prepared in Python.
 *
 * Same equations, same order of operations and the same iterations as the Python versions (kept as the fallback
 * and as the reference of tests/test_contact_kernel.py: ContactModel.integrate_numpy, SteadyTire.solve_height and
 * solve_load with native=False); the comments of contact.py say where each line comes from
 * (ref. 4.1, 4.3 b, 8.5, seed 000 eq. 2.4, decisions D8, D9, D24-D29 of docs/physics.md). Plain C99 and libm,
 * no fast-math: the build keeps IEEE semantics so that the results agree with numpy to rounding.
 */
#include <math.h>

static const double HALF_PI = 1.5707963267948966; /* 0.5 * math.pi, the same double */

/* constants of one tire on one soil, in ContactModel's order */
enum { M_R, M_B, M_TAN_PHI, M_COHESION, M_KX, M_KY, M_BULL_GAMMA, M_BULL_C, M_EXIT_0, M_EXIT_1, M_EXIT_ANGLE,
       M_C0, M_C1, M_C0F, M_C1F, M_SECTION_HEIGHT, M_DEFLECTION_RATIO, M_NOMINAL_PRESSURE, M_CARCASS_LOAD,
       M_CARCASS_PRESSURE, M_MAX_DEFLECTION_FRACTION, M_MAX_SINKAGE_RADII, M_COUNT };
/* outputs of the integral, then of the pose the solves end at */
enum { O_GROSS, O_COMPACTION, O_FZ, O_TORQUE, O_FYS, O_MX, O_MZ, O_FYB, O_BULL_MX, O_BULL_MZ, O_MAX_DEPTH,
       O_SIGMA_PEAK, O_THETA_R, O_THETA_M, O_X_R, O_X_F, O_COUNT, O_HUB = O_COUNT, O_DEFLECTION, O_THETA_F,
       O_POSE_COUNT };
/* status of the solves: anything but OK makes steady.py rerun the point in Python, which raises its own error */
enum { OK = 0, FAILED = 1 };

typedef struct {
    double k, n, memory, rut, k_u;
} law_t;

static double pressure(const law_t *law, double depth)
{
    double h = depth > 0.0 ? depth : 0.0;
    if (law->memory <= 0.0 || h > law->memory)
        return law->k * pow(h, law->n);
    double reload = law->k_u * (h - law->rut);
    return reload > 0.0 ? reload : 0.0;
}

static double profile_radius(double R, double deflection, double theta)
{
    if (deflection <= 0.0)
        return R;
    double c = cos(theta);
    return c > (R - deflection) / R ? (R - deflection) / (c > 1e-12 ? c : 1e-12) : R;
}

static double shear_g(double u) /* (1 - exp(-u)) / u, -> 1 at u -> 0 */
{
    u = u > 1e-12 ? u : 1e-12;
    return -expm1(-u) / u;
}

static double width_mean_shear(double e_front, double side_depth, double width) /* D24, contact.py */
{
    double e = e_front > 1e-12 ? e_front : 1e-12;
    double y_star = side_depth > 1e-300 ? side_depth : 1e-300;
    if (side_depth >= width)
        return 1.0 - shear_g(e * width / y_star);
    double frac = y_star / width < 1.0 ? y_star / width : 1.0;
    return frac * (1.0 - shear_g(e)) + (1.0 - frac) * -expm1(-e);
}

int contact_kernel_count(void) { return O_COUNT; }
int contact_kernel_pose_count(void) { return O_POSE_COUNT; }
int contact_kernel_model_count(void) { return M_COUNT; }

/* model: M_COUNT constants of the tire on the soil; u, w_half: the nodes on [0, 1] and half the weights.
 * Pose: hub height, clamped slip s, lateral slip q, theta_m / theta_top, deflection, entry angle theta_f > 0.
 * Law: k, n, memory sinkage, rut surface, k_u (PressureSinkage). out: O_COUNT values. */
int contact_kernel(const double *model, const double *u, const double *w_half, int nodes,
                   double hub, double s, double q, double peak_fraction, double deflection, double theta_f,
                   double law_k, double law_n, double law_memory, double law_rut, double law_k_u, double *out)
{
    const double R = model[M_R], b = model[M_B], tan_phi = model[M_TAN_PHI], cohesion = model[M_COHESION];
    const double K_x = model[M_KX], K_y = model[M_KY];
    const law_t law = {law_k, law_n, law_memory, law_rut, law_k_u};

    double theta_top = theta_f < HALF_PI ? theta_f : HALF_PI;
    double roll = s >= 0.0 ? 1.0 : 1.0 + s, travel = s >= 0.0 ? 1.0 - s : 1.0;
    /* D29: the exit ratio grows with the slip against the total travel speed V (soil_response.total_slip) */
    double speed = hypot(travel, fabs(q)), total_slip = fabs(roll - speed) / (roll > speed ? roll : speed);
    double ratio = model[M_EXIT_0] + model[M_EXIT_1] * total_slip;
    ratio = ratio > 0.0 ? ratio : 0.0;
    double rear_extent = model[M_EXIT_ANGLE] + ratio * theta_f;
    double theta_r = -(rear_extent < theta_top ? rear_extent : theta_top);
    double theta_m = peak_fraction * theta_top;
    double theta_lo = q == 0.0 ? theta_r : -theta_top;
    /* one Gauss rule per region (contact.py): front, rear in the rut, behind the exit point (sidewall only) */
    double span[3] = {theta_top - theta_m, theta_m - theta_r, theta_r - theta_lo};
    double start[3] = {theta_m, theta_r, theta_lo};
    double x_top = R * sin(theta_top);
    double map_span = theta_m - theta_r > 1e-12 ? theta_m - theta_r : 1e-12;
    double abs_q = fabs(q);
    double x_entry = R * sin(theta_f);
    double side = q != 0.0 ? copysign(1.0, q) : 0.0;

    double gross = 0, compaction = 0, Fz = 0, torque = 0, Fys = 0, Mx = 0, Mz = 0;
    double Fyb = 0, bull_mx = 0, bull_mz = 0, max_depth = -INFINITY, sigma_peak = 0;
    double side_fx = 0, side_fz = 0, side_torque_x = 0, side_torque_z = 0; /* sidewall friction (D28) */
    for (int i = 0; i < 3 * nodes; i++) {
        int region = i / nodes, k = i % nodes;
        double theta = start[region] + u[k] * span[region];
        double weight = w_half[k] * span[region];
        double cos_t = cos(theta), sin_t = sin(theta);
        double r = profile_radius(R, deflection, theta);
        double depth = r * cos_t, x = r * sin_t;
        if (depth > max_depth)
            max_depth = depth;

        double sigma, on_rim, side_share;
        if (region == 0) {
            sigma = pressure(&law, depth - hub);
            on_rim = side_share = 1.0;
            if (i == 0)
                sigma_peak = sigma;
        } else if (region == 1) { /* in the rut: Wong & Reece's mapping of the front (ref. 4.1) */
            double mapped = theta_top - (theta - theta_r) / map_span * (theta_top - theta_m);
            sigma = pressure(&law, profile_radius(R, deflection, mapped) * cos(mapped) - hub);
            on_rim = side_share = 1.0;
        } else { /* D26: behind the exit point, the sidewall only */
            sigma = 0.0;
            on_rim = 0.0;
            side_share = q == 0.0 ? 0.0 : fmin((x_top - x) * abs_q / (travel > 1e-300 ? travel : 1e-300), b) / b;
        }

        double arc = R * (theta_f - theta);
        double j_x = roll * arc - travel * (x_entry - x), j_y = q * arc;
        double e = sqrt((j_x / K_x) * (j_x / K_x) + (j_y / K_y) * (j_y / K_y));
        double j = sqrt(j_x * j_x + j_y * j_y);
        j = j > 1e-300 ? j : 1e-300;
        double tau = on_rim * (cohesion + sigma * tan_phi) * width_mean_shear(e, fabs(j_y), b) / j;
        double tau_x = tau * j_x, tau_y = tau * j_y;

        double dA = weight * (b * r), rdA = dA * r;
        gross += dA * (tau_x * cos_t);
        compaction += dA * (sigma * sin_t);
        Fz += dA * (sigma * cos_t + tau_x * sin_t);
        torque += rdA * tau_x;
        Fys += dA * tau_y;
        Mx += rdA * (cos_t * tau_y);
        Mz += rdA * (sin_t * tau_y);

        /* lateral bulldozing on the leading in-ground sidewall (D8, D24) */
        double d_bottom = depth - hub > 0.0 ? depth - hub : 0.0;
        double d_top = -hub - depth > 0.0 ? -hub - depth : 0.0;
        d_top = d_top < d_bottom ? d_top : d_bottom;
        /* D27: the face's in-plane slip against the soil beside it, at 2/3 of the face depth (contact.py) */
        double z_a = hub + (2.0 / 3.0) * d_bottom;
        z_a = z_a > 0.0 ? z_a : 0.0;
        double slide_x = travel - roll * z_a / R, slide_z = -roll * x / R;
        double slide = sqrt(slide_x * slide_x + slide_z * slide_z);
        double mobilised = 0.0;
        if (q != 0.0) { /* D27: soil stays against a face point for the shorter of the travel and sweep times */
            double t_travel = (x_top - x > 0.0 ? x_top - x : 0.0) / (travel > 1e-300 ? travel : 1e-300);
            double t_sweep = R * (theta_f - theta) / (roll > 1e-300 ? roll : 1e-300);
            double pushed = abs_q * (t_travel < t_sweep ? t_travel : t_sweep);
            mobilised = -expm1(-pushed / K_y);
        }
        mobilised *= side_share;
        double q_g = model[M_BULL_GAMMA] * (d_bottom * d_bottom - d_top * d_top) * mobilised;
        double q_c = model[M_BULL_C] * (d_bottom - d_top) * mobilised;
        double dx = weight * r * cos_t;
        Fyb += dx * (q_g + q_c);
        bull_mx += dx * (hub * (q_g + q_c) + d_bottom * (q_g * (2.0 / 3.0) + q_c * 0.5));
        bull_mz += dx * (x * (q_g + q_c));
        /* D28: Coulomb friction on the pressed face along its slip velocity, sideways part included */
        double slip_speed = sqrt(slide * slide + q * q);
        double friction = tan_phi * dx * (q_g + q_c) / (slip_speed > 1e-300 ? slip_speed : 1e-300);
        double fx = -friction * slide_x, fz = -friction * slide_z;
        side_fx += fx;
        side_fz += fz;
        side_torque_x += z_a * fx;
        side_torque_z += x * fz;
    }
    out[O_GROSS] = gross + side_fx;
    out[O_COMPACTION] = compaction;
    out[O_FZ] = Fz + side_fz;
    out[O_TORQUE] = torque + (side_torque_x + side_torque_z);
    out[O_FYS] = -Fys;
    out[O_MX] = -Mx;
    out[O_MZ] = -Mz;
    out[O_FYB] = -side * Fyb;
    out[O_BULL_MX] = -side * bull_mx + side * 0.5 * b * side_fz;
    out[O_BULL_MZ] = -side * bull_mz - side * 0.5 * b * side_fx;
    out[O_MAX_DEPTH] = max_depth;
    out[O_SIGMA_PEAK] = sigma_peak;
    out[O_THETA_R] = theta_r;
    out[O_THETA_M] = theta_m;
    out[O_X_R] = profile_radius(R, deflection, theta_r) * sin(theta_r);
    out[O_X_F] = R * sin(theta_top);
    return 0;
}

static double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* ContactModel.evaluate for a prepared law: clamps, entry angle (ref. 3.1, D25), airborne, integral. Returns
 * theta_f (0: airborne, out's forces zero). */
static double evaluate(const double *model, const double *u, const double *w_half, int nodes, const double *law,
                       double hub, double s, double q, double peak_fraction, double deflection, double *out)
{
    const double R = model[M_R];
    s = clamp(s, -1.0, 1.0);
    q = clamp(q, -1e6, 1e6); /* MAX_LATERAL_SLIP */
    peak_fraction = clamp(peak_fraction, 0.0, 1.0);
    double surface_depth = hub + law[3];
    double theta_f = surface_depth >= R - deflection ? 0.0 : acos(surface_depth / R > -1.0 ? surface_depth / R : -1.0);
    if (theta_f <= 0.0) {
        for (int i = 0; i < O_COUNT; i++)
            out[i] = 0.0;
        return 0.0;
    }
    contact_kernel(model, u, w_half, nodes, hub, s, q, peak_fraction, deflection, theta_f, law[0], law[1], law[2],
                   law[3], law[4], out);
    return theta_f;
}

static double depth_at(const double *law, double pressure) /* PressureSinkage.depth_at */
{
    if (law[2] > 0.0 && pressure <= law[5])
        return law[3] + pressure / law[4];
    return pow(pressure / law[0], 1.0 / law[1]);
}

/* The law arrays below: k, n, memory sinkage, rut surface, k_u, p_u of a PressureSinkage. */

/* SteadyTire.solve_height after its law: rigid, or flexible with the theta_m fixed point on the load (seed 000
 * eq. 2.5, D3, D20). load_hint NaN: none. out: O_POSE_COUNT values. */
int height_kernel(const double *model, const double *u, const double *w_half, int nodes, const double *law,
                  double hub, double s, double q, double p_i, double load_hint, double *out)
{
    const double R = model[M_R];
    if (hub < -(law[3] + (model[M_MAX_SINKAGE_RADII] - 1.0) * R))
        return FAILED; /* buried beyond the model: steady.py names the bound */
    double depth_limit = depth_at(law, p_i + model[M_CARCASS_PRESSURE]);
    double deflection = R - hub - depth_limit;
    deflection = deflection > 0.0 ? deflection : 0.0;
    double max_deflection = model[M_MAX_DEFLECTION_FRACTION] * model[M_SECTION_HEIGHT];
    deflection = deflection < max_deflection ? deflection : max_deflection;
    double rigid_peak = model[M_C0] + model[M_C1] * fabs(clamp(s, -1.0, 1.0));
    double theta_f;
    if (deflection <= 0.0) {
        theta_f = evaluate(model, u, w_half, nodes, law, hub, s, q, rigid_peak, deflection, out);
    } else {
        double kappa_rigid = model[M_C0] + model[M_C1] * fabs(s);
        double nominal = model[M_DEFLECTION_RATIO] * R;
        double handover = deflection / (nominal > 1e-6 ? nominal : 1e-6);
        handover = handover < 1.0 ? handover : 1.0;
        int hinted = !isnan(load_hint);
        double load = load_hint;
        if (!hinted) {
            evaluate(model, u, w_half, nodes, law, hub, s, q, rigid_peak, deflection, out);
            load = out[O_FZ];
        }
        theta_f = 0.0;
        for (int i = 0; i < (hinted ? 1 : 12); i++) {
            double kappa_flex = model[M_C0F] * p_i * load / (model[M_NOMINAL_PRESSURE] * model[M_CARCASS_LOAD])
                                + model[M_C1F] * fabs(s);
            double kappa = kappa_rigid + (clamp(kappa_flex, 0.0, 1.0) - kappa_rigid) * handover;
            theta_f = evaluate(model, u, w_half, nodes, law, hub, s, q, kappa, deflection, out);
            if (fabs(out[O_FZ] - load) <= 1e-9 * (load > 1.0 ? load : 1.0))
                break;
            load = out[O_FZ];
        }
    }
    out[O_HUB] = hub;
    out[O_DEFLECTION] = deflection;
    out[O_THETA_F] = theta_f;
    return isfinite(out[O_FZ]) ? OK : FAILED;
}

typedef struct {
    const double *model, *u, *w_half, *law;
    int nodes;
    double s, q, p_i, load;
    double *out;
    int status;
    double last_z; /* the depth out holds the pose of: the solves end there without evaluating it again */
} load_problem_t;

static double residual(load_problem_t *p, double z) /* solve_load's residual: Fz at tire bottom depth z - load */
{
    if (height_kernel(p->model, p->u, p->w_half, p->nodes, p->law, p->model[M_R] - z, p->s, p->q, p->p_i, p->load,
                      p->out) != OK)
        p->status = FAILED;
    p->last_z = z;
    return p->out[O_FZ] - p->load;
}

/* SteadyTire._secant: the root near guess in (z_low, z_max], or NAN */
static double secant(load_problem_t *p, double guess, double z_low, double z_max)
{
    double z0 = guess, z1 = guess * (1.0 + 1e-3) + 1e-7;
    z1 = z1 < z_max ? z1 : z_max;
    double f0 = residual(p, z0), f1 = residual(p, z1);
    for (int i = 0; i < 12 && p->status == OK; i++) {
        if (f1 == f0)
            return NAN;
        double z_next = z1 - f1 * (z1 - z0) / (f1 - f0);
        z0 = z1;
        z1 = z_next;
        f0 = f1;
        if (!(z_low < z1 && z1 <= z_max))
            return NAN;
        f1 = residual(p, z1);
        if (fabs(z1 - z0) <= 1e-10 * (z1 > 1e-3 ? z1 : 1e-3) && fabs(f1) <= 1e-6 * (p->load > 1.0 ? p->load : 1.0))
            return z1;
    }
    return NAN;
}

/* Brent's method with the steps scipy.optimize.brentq takes (its C implementation, maxiter 100), so that the root
 * is the one the Python reference finds; a sign error, no convergence or a NaN residual fails. fa, fb: the
 * residuals at xa, xb where the bracket search has them (the residual is a pure function), else NaN. */
static double brent(load_problem_t *p, double xa, double xb, double fa, double fb, double xtol, double rtol)
{
    double xpre = xa, xcur = xb, xblk = 0.0, fblk = 0.0, spre = 0.0, scur = 0.0;
    double fpre = isnan(fa) ? residual(p, xpre) : fa, fcur = isnan(fb) ? residual(p, xcur) : fb;
    if (isnan(fpre) || isnan(fcur))
        p->status = FAILED;
    if (p->status != OK)
        return NAN;
    if (fpre == 0.0)
        return xpre;
    if (fcur == 0.0)
        return xcur;
    if (signbit(fpre) == signbit(fcur)) {
        p->status = FAILED;
        return NAN;
    }
    for (int i = 0; i < 100; i++) {
        if (fpre != 0.0 && fcur != 0.0 && signbit(fpre) != signbit(fcur)) {
            xblk = xpre;
            fblk = fpre;
            spre = scur = xcur - xpre;
        }
        if (fabs(fblk) < fabs(fcur)) { /* keep the best estimate in xcur */
            xpre = xcur, xcur = xblk, xblk = xpre;
            fpre = fcur, fcur = fblk, fblk = fpre;
        }
        double delta = (xtol + rtol * fabs(xcur)) / 2.0;
        double sbis = (xblk - xcur) / 2.0;
        if (fcur == 0.0 || fabs(sbis) < delta)
            return xcur;
        if (fabs(spre) > delta && fabs(fcur) < fabs(fpre)) {
            double stry;
            if (xpre == xblk) { /* interpolate */
                stry = -fcur * (xcur - xpre) / (fcur - fpre);
            } else { /* extrapolate */
                double dpre = (fpre - fcur) / (xpre - xcur), dblk = (fblk - fcur) / (xblk - xcur);
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre));
            }
            double bound = 3.0 * fabs(sbis) - delta;
            if (2.0 * fabs(stry) < (fabs(spre) < bound ? fabs(spre) : bound)) {
                spre = scur;
                scur = stry;
            } else {
                spre = scur = sbis;
            }
        } else {
            spre = scur = sbis;
        }
        xpre = xcur;
        fpre = fcur;
        xcur += fabs(scur) > delta ? scur : (sbis > 0.0 ? delta : -delta);
        fcur = residual(p, xcur);
        if (isnan(fcur) || p->status != OK) {
            p->status = FAILED;
            return NAN;
        }
    }
    p->status = FAILED;
    return NAN;
}

/* SteadyTire.solve_load for load > 0 after its law and rut surface; guess NaN: none. out: the pose carrying the
 * load (O_POSE_COUNT values). FAILED also where the load cannot be carried: steady.py reruns and names it. */
int load_kernel(const double *model, const double *u, const double *w_half, int nodes, const double *law,
                double s, double q, double p_i, double load, double surface, double guess, double *out)
{
    const double R = model[M_R];
    load_problem_t p = {model, u, w_half, law, nodes, s, q, p_i, load, out, OK, NAN};
    double z_low = surface, z_max = surface + model[M_MAX_SINKAGE_RADII] * R;
    double z = NAN;
    if (!isnan(guess) && z_low < guess && guess < z_max)
        z = secant(&p, guess, z_low, z_max);
    if (isnan(z) && p.status == OK) {
        double z_high = surface + 0.01 * R, f_low = NAN, f_high;
        while (p.status == OK && (f_high = residual(&p, z_high)) < 0.0) {
            if (z_high >= z_max)
                return FAILED;
            z_low = z_high;
            f_low = f_high;
            z_high = 2.0 * z_high < z_max ? 2.0 * z_high : z_max;
        }
        if (p.status == OK)
            z = brent(&p, z_low, z_high, f_low, f_high, 1e-10, 1e-10);
    }
    if (p.status != OK || isnan(z))
        return FAILED;
    if (z == p.last_z) /* out holds height_kernel(R - z, load hint) already */
        return OK;
    return height_kernel(model, u, w_half, nodes, law, R - z, s, q, p_i, load, out);
}

/* Many points in one call (batch.py): point i has its law at laws + 6 i, its output at out + O_POSE_COUNT i.
 * by_load: pose is the load (surface the rut surface of load_kernel), else the hub height. status[i]: OK or FAILED
 * (batch.py reruns a failed point with the single-point API, which names the reason). */
void batch_kernel(const double *model, const double *u, const double *w_half, int nodes, int by_load, long count,
                  const double *laws, const double *s, const double *q, const double *p_i, const double *pose,
                  const double *surface, double *out, int *status)
{
    for (long i = 0; i < count; i++) {
        double *point_out = out + O_POSE_COUNT * i;
        const double *law = laws + 6 * i;
        status[i] = by_load ? load_kernel(model, u, w_half, nodes, law, s[i], q[i], p_i[i], pose[i], surface[i], NAN,
                                          point_out)
                            : height_kernel(model, u, w_half, nodes, law, pose[i], s[i], q[i], p_i[i], NAN, point_out);
    }
}

/* One-buffer entry points for calls from Python: ctypes converts each argument at about 0.2 us, so a call passes
 * two pointers. ctx: the M_COUNT model constants, the node count, then the nodes u and the half weights.
 * io: inputs from io[0], outputs (O_POSE_COUNT, or O_COUNT for contact_call) from io[IO_OUT]. */
enum { IO_OUT = 16, IO_SIZE = IO_OUT + O_POSE_COUNT };
int contact_kernel_io_size(void) { return IO_SIZE; }
int contact_kernel_io_out(void) { return IO_OUT; }

#define CTX_ARGS ctx, ctx + M_COUNT + 1, ctx + M_COUNT + 1 + (int)ctx[M_COUNT], (int)ctx[M_COUNT]

/* io: hub, s, q, peak fraction, deflection, theta_f, law (6) */
int contact_call(const double *ctx, double *io)
{
    return contact_kernel(CTX_ARGS, io[0], io[1], io[2], io[3], io[4], io[5], io[6], io[7], io[8], io[9], io[10],
                          io + IO_OUT);
}

/* io: law (6), hub, s, q, p_i, load hint (NaN: none) */
int height_call(const double *ctx, double *io)
{
    return height_kernel(CTX_ARGS, io, io[6], io[7], io[8], io[9], io[10], io + IO_OUT);
}

/* io: law (6), s, q, p_i, load, rut surface, guess (NaN: none) */
int load_call(const double *ctx, double *io)
{
    return load_kernel(CTX_ARGS, io, io[6], io[7], io[8], io[9], io[10], io[11], io + IO_OUT);
}

/* One step of both deflection states of the terramechanics tire (transient.py TransientTire._longitudinal and
 * _lateral with carcass.py's deflect, advance, kinematic_force, secant_slip_stiffness, slip_weight,
 * standstill_damping, soil_slip_stiffness, series_stiffness, torque_lever and soil_shear_limit), compiled.
 *
 * The Python stays the reference and the fallback: this is the same arithmetic, operation for operation in the
 * same order, so that the results are the same doubles (compiled without fused multiply-add or fast-math; exp and
 * sqrt are libm's, as Python's math module calls them; hypot comes in from Python, whose math.hypot is its own).
 * Python's min / max keep the first argument unless the second is strictly smaller / larger: PY_MIN / PY_MAX do the
 * same, so that signed zeros come out as in Python. tests/test_carcass_step.py pins the identity.
 */
#include <math.h>

#define PY_MIN(a, b) ((b) < (a) ? (b) : (a))
#define PY_MAX(a, b) ((b) > (a) ? (b) : (a))

/* constants (carcass_step_constants in transient.py) */
enum { C_COHESION, C_TAN_PHI, C_WIDTH, C_K_X, C_K_Y, C_STIFF_X, C_DAMP_X, C_STIFF_Y, C_DAMP_Y, C_LOW_SPEED, C_RADIUS,
       C_V_N, C_DAMPING_RATIO, C_WHEEL_SHARE, C_COUNT };
/* io: inputs, then outputs from IO_OUT */
enum { I_CARCASS_FORCE, I_LATERAL_FORCE, I_CARCASS_LEVER, I_KINEMATIC, I_KINEMATIC_Y, I_BULLDOZING, I_DIRECTION,
       I_SLIP, I_Q_KIN, I_V_X, I_V_Y, I_ROLL_X, I_HYPOT, I_DT, I_FIRST, I_FZ, I_CONTACT_LENGTH, I_STATE_FX,
       I_STATE_MY, I_ROLLING_RADIUS, I_MX_CONTACT, I_FY_CONTACT, I_STATE_MZ, I_BULL_MZ, I_BULLDOZING_MZ, IO_OUT };
enum { O_CARCASS_FORCE, O_LATERAL_FORCE, O_CARCASS_LEVER, O_FX, O_MY, O_FY, O_MX, O_MZ, O_MOVING, O_COUNT };

int carcass_step_layout(int which)
{
    return which == 0 ? C_COUNT : which == 1 ? IO_OUT : O_COUNT;
}

static double series_stiffness(double carcass, double soil)
{
    if (!(soil > 0.0) || isinf(soil))
        return carcass;
    return carcass * soil / (carcass + soil);
}

/* carcass.standstill_damping; nonzero *fail where Python would divide by zero (it then raises) */
static double standstill_damping(const double *c, double damping, double stiffness, double load, double hub_speed,
                                 double wheel_speed, double dt, int *fail)
{
    double low_speed = c[C_LOW_SPEED];
    double spin = c[C_WHEEL_SHARE] * low_speed;
    if (wheel_speed >= spin || load <= 0.0)
        return damping;
    double impedance = sqrt(stiffness * load / 9.80665);
    if (impedance == 0.0 || spin == 0.0) {
        *fail = 1;
        return damping;
    }
    double band = PY_MAX(low_speed, 2.0 * load / impedance);
    double share = (1.0 - wheel_speed / spin) * PY_MAX(0.0, 1.0 - hub_speed / band);
    double target = 2.0 * c[C_DAMPING_RATIO] * impedance;
    if (dt > 0.0)
        target = PY_MIN(target, load / 9.80665 / dt);
    return damping + share * PY_MAX(0.0, target - damping);
}

/* carcass.deflect with carcass.advance: out[0] the new spring force, out[1] the force on the wheel */
static void deflect(double spring_force, double steady_force, double slip, double slip_stiffness, double weight,
                    double normalising_speed, double loading_stiffness, double unloading_stiffness, double damping,
                    double dt, int first, double *out)
{
    double target = weight * steady_force + (1.0 - weight) * slip_stiffness * slip;
    if (first)
        spring_force = target;
    double secant = fabs(target) >= slip_stiffness * fabs(slip) ? slip_stiffness : fabs(target) / fabs(slip);
    int loading = target * spring_force >= 0.0 && fabs(target) >= fabs(spring_force);
    double stiffness = loading ? loading_stiffness : unloading_stiffness;
    double resist = damping + secant / normalising_speed;
    if (resist <= 0.0) {
        out[0] = out[1] = target;
        return;
    }
    spring_force = target + (spring_force - target) * exp(-dt * stiffness / resist);
    out[0] = spring_force;
    out[1] = spring_force + damping * (target - spring_force) / resist;
}

/* 0: io[IO_OUT ...] written; 1: a division Python would refuse, nothing written (the caller runs the Python) */
int carcass_step(const double *c, double *io)
{
    double direction = io[I_DIRECTION], v_x = io[I_V_X], roll = fabs(io[I_ROLL_X]), dt = io[I_DT];
    double load = io[I_FZ], length = io[I_CONTACT_LENGTH], v_n = c[C_V_N];
    int first = io[I_FIRST] != 0.0, fail = 0;
    double limit = c[C_COHESION] * (c[C_WIDTH] * length) + PY_MAX(load, 0.0) * c[C_TAN_PHI];
    double x[2], y[2];

    /* TransientTire._longitudinal */
    double rolling = PY_MAX(v_x, roll);
    double weight = PY_MIN(1.0, rolling / v_n);
    double damping = standstill_damping(c, c[C_DAMP_X], c[C_STIFF_X], load, v_x, roll, dt, &fail);
    deflect(io[I_CARCASS_FORCE], direction * io[I_KINEMATIC], direction * io[I_SLIP],
            limit * length / (2.0 * c[C_K_X]), weight, rolling + v_n, series_stiffness(c[C_STIFF_X], limit / c[C_K_X]),
            c[C_STIFF_X], damping, dt, first, x);
    double contact = direction * weight * io[I_STATE_FX];
    double torque = direction * weight * io[I_STATE_MY];
    double lever = io[I_CARCASS_LEVER] != 0.0 ? io[I_CARCASS_LEVER] : io[I_ROLLING_RADIUS];
    if (fabs(contact) > 1.0)
        lever = -torque / contact;
    lever = PY_MIN(PY_MAX(lever, 0.0), 2.0 * c[C_RADIUS]);
    double My = torque - lever * (x[1] - contact);

    /* TransientTire._lateral */
    double fastest = PY_MAX(PY_MAX(v_x, roll), fabs(io[I_V_Y]));
    double moving = PY_MIN(1.0, fastest / v_n);
    double damping_y = standstill_damping(c, c[C_DAMP_Y], c[C_STIFF_Y], load, io[I_HYPOT], roll, dt, &fail);
    deflect(io[I_LATERAL_FORCE], direction * (io[I_KINEMATIC_Y] + io[I_BULLDOZING]), -(direction * io[I_Q_KIN]),
            limit * length / (2.0 * c[C_K_Y]), moving, PY_MAX(v_x, roll) + v_n,
            series_stiffness(c[C_STIFF_Y], limit / c[C_K_Y]), c[C_STIFF_Y], damping_y, dt, first, y);
    if (fail)
        return 1;

    double *out = io + IO_OUT;
    out[O_CARCASS_FORCE] = x[0];
    out[O_LATERAL_FORCE] = y[0];
    out[O_CARCASS_LEVER] = lever;
    out[O_FX] = x[1];
    out[O_MY] = My;
    out[O_FY] = y[1];
    out[O_MX] = direction * moving * io[I_MX_CONTACT]
                + io[I_ROLLING_RADIUS] * (y[1] - direction * moving * io[I_FY_CONTACT]);
    out[O_MZ] = (io[I_STATE_MZ] - io[I_BULL_MZ] + io[I_BULLDOZING_MZ]) * moving;
    out[O_MOVING] = moving;
    return 0;
}

/* motor_rotor.c - Kloss induction motor -> belt ratio -> rotor with friction (dembody example FMU).
 *
 * Thesis Eq. 131-133 and Table 4-6 (docs/machine_models.md); the same equations as
 * dembody.mbs.MachineMotorRotor:
 *   f(t)  inverter ramp f_start -> f_end over ramp_time from t_ramp_start [Hz]
 *   w_ref = 2 pi f / p,  w_m = ratio * omega,  M_N = P_N / (2 pi n_N / 60),  M_k = breakdown_factor M_N
 *   M = 2 M_k s_k w_ref (w_ref - w_m) / (s_k^2 w_ref^2 + (w_ref - w_m)^2)      (Eq. 131-132 times w_ref^2)
 *   M_k scaled by f / rated_frequency when breakdown_scaling = 1 (0: constant M_k)
 *   (J_rotor + ratio^2 J_motor + m_e r_e^2) omega' = ratio M - c omega - T_c tanh(omega / w_eps)
 *                                                   - m_e g r_e sin(theta + phi_e) + torque_z
 */
#include "model_vars.h"

static void model_initialize(double *r) {
    r[VR_theta] = r[VR_theta0];
    r[VR_omega] = r[VR_omega0];
}

static double frequency(const double *r, double t) {
    const double t0 = r[VR_t_ramp_start], T = r[VR_ramp_time];
    if (t <= t0) return r[VR_f_start];
    if (T <= 0.0 || t >= t0 + T) return r[VR_f_end];
    return r[VR_f_start] + (r[VR_f_end] - r[VR_f_start]) * (t - t0) / T;
}

static double motor_torque(const double *r, double f, double wm) {
    const double mn = r[VR_rated_power] / (2.0 * M_PI * r[VR_rated_speed_rpm] / 60.0);
    const double scale = r[VR_breakdown_scaling] != 0.0 ? f / r[VR_rated_frequency] : 1.0;
    const double mk = scale * r[VR_breakdown_factor] * mn, sk = r[VR_breakdown_slip];
    const double wref = 2.0 * M_PI * f / r[VR_pole_pairs], dw = wref - wm;
    const double den = sk * sk * wref * wref + dw * dw;
    return den == 0.0 ? 0.0 : 2.0 * mk * sk * wref * dw / den;
}

static void model_derivatives(const double *r, double t, const double *x, double *dx) {
    const double i = r[VR_ratio], w = x[1];
    const double m = motor_torque(r, frequency(r, t), i * w);
    const double fr = r[VR_viscous_friction] * w + r[VR_coulomb_friction] * tanh(w / r[VR_friction_speed]);
    const double me = r[VR_eccentric_mass], re = r[VR_eccentric_radius];
    const double te = -me * r[VR_gravity] * re * sin(x[0] + r[VR_eccentric_phase]);
    dx[0] = w;
    dx[1] = (i * m - fr + te + r[VR_torque_z]) / (r[VR_rotor_inertia] + i * i * r[VR_motor_inertia] + me * re * re);
}

static void model_outputs(double *r, double t) {
    double x[2] = {r[VR_theta], r[VR_omega]}, dx[2];
    const double f = frequency(r, t), wm = r[VR_ratio] * r[VR_omega];
    model_derivatives(r, t, x, dx);
    r[VR_der_theta] = dx[0];
    r[VR_der_omega] = dx[1];
    r[VR_frequency] = f;
    r[VR_motor_speed] = wm;
    r[VR_motor_torque] = motor_torque(r, f, wm);
    r[VR_power] = r[VR_motor_torque] * wm;
}

#ifdef DEMBODY_FMI3 /* set by `dembody fmu build --fmi 3` */
#include "fmi3_framework.c"
#else
#include "fmi2_framework.c"
#endif

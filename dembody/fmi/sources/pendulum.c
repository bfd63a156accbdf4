/* pendulum.c - plane pendulum with an external force at the bob (dembody example FMU).
 *
 * Point mass m on a massless rod of length L, pivot at the origin, plane x-y, gravity g along -y,
 * angle phi from the downward vertical (positive about +z). Bob at (x, y) = (L sin phi, -L cos phi).
 *   m L^2 phi'' = -m g L sin(phi) - damping phi' + x force_y - y force_x + torque_z
 * (force at the bob [N], world frame; torque_z [N m] about the bob, i.e. about +z).
 * The same equations as dembody.mbs.MachinePendulum (docs/machine_models.md).
 */
#include "model_vars.h"

static void model_initialize(double *r) {
    r[VR_phi] = r[VR_phi0];
    r[VR_omega] = r[VR_omega0];
}

static void model_derivatives(const double *r, double t, const double *x, double *dx) {
    const double L = r[VR_L], m = r[VR_m];
    const double s = sin(x[0]), c = cos(x[0]);
    const double px = L * s, py = -L * c;
    (void)t;
    dx[0] = x[1];
    dx[1] = (-m * r[VR_g] * L * s - r[VR_damping] * x[1] + px * r[VR_force_y] - py * r[VR_force_x] + r[VR_torque_z]) /
            (m * L * L);
}

static void model_outputs(double *r, double t) {
    const double L = r[VR_L], phi = r[VR_phi], w = r[VR_omega];
    double x[2] = {phi, w}, dx[2];
    const double s = sin(phi), c = cos(phi);
    model_derivatives(r, t, x, dx);
    r[VR_der_phi] = dx[0];
    r[VR_der_omega] = dx[1];
    r[VR_x] = L * s;
    r[VR_y] = -L * c;
    r[VR_vx] = L * w * c;
    r[VR_vy] = L * w * s;
    r[VR_energy] = 0.5 * r[VR_m] * L * L * w * w + r[VR_m] * r[VR_g] * L * (1.0 - c);
}

#ifdef DEMBODY_FMI3 /* set by `dembody fmu build --fmi 3` */
#include "fmi3_framework.c"
#else
#include "fmi2_framework.c"
#endif

/* Inverse-dynamics block (model-based equivalent part, computed torque) in C, as the numba twin
 * spherectl.controllers._twin_model:inverse_dynamics_output. Needs spherectl/motor/_dynamics.c.
 * u = (qd_ddot, e, edot, q, qdot); tau = H(q) a + N(q, qdot), a = qd_ddot + kd edot + kp e. */
SC_FN void sc_inverse_dynamics_output(double t, const sc_real *x, const sc_real *u, sc_real *y, sc_real Ia,
                                      sc_real Ip, sc_arr fr, sc_real mgl, sc_arr kp, sc_arr kd)
{
    sc_real a0 = u[0] + kd.d[0] * u[6] + kp.d[0] * u[3];
    sc_real a1 = u[1] + kd.d[1] * u[7] + kp.d[1] * u[4];
    sc_real a2 = u[2] + kd.d[2] * u[8] + kp.d[2] * u[5];
    (void)t; (void)x;
    sc_inverse(u[9], u[10], u[12], u[13], u[14], a0, a1, a2, Ia, Ip, fr.d[0], fr.d[1], fr.d[2], mgl, y);
}

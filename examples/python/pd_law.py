"""A PD attitude law in Python, the twin of examples/custom_controller's C++ law "pd": the same gains,
the same trim-point effectiveness G = M_delta(trim)^-1 I, the same arithmetic in the same order, so
that both fly the same bits (tests/python checks it).

    import ftcmc, pd_law
    ftcmc.register_law("pypd", pd_law.PdLaw)
    run = ftcmc.simulate("paper", variant="pypd")
"""
import math

import ftcmc
import numpy as np

PI = 3.141592653589793
TWO_PI = 6.283185307179586


def wrap_pi(a):
    """An angle difference wrapped to [-pi, pi), as ftcmc's control::wrap_pi."""
    a = math.fmod(a + PI, TWO_PI)
    if a < 0:
        a += TWO_PI
    return a - PI


class PdLaw(ftcmc.Law):
    """PD attitude law with trim-point effectiveness (examples/python)"""
    settings = {"kp": 100.0, "kd": 20.0}  # a critically damped 10 rad/s attitude loop
    units = {"kp": "1/s^2", "kd": "1/s"}

    def __init__(self, context, settings):
        super().__init__(context, settings)
        self.kp, self.kd = settings["kp"], settings["kd"]
        self.G = [[float(context["G"][i, j]) for j in range(3)] for i in range(3)]
        self.trim = (context["trim_delta_e_rad"], context["trim_delta_a_rad"], context["trim_delta_r_rad"])
        self.limit = (context["delta_e_max_rad"], context["delta_a_max_rad"], context["delta_r_max_rad"])

    def step(self, x):
        # x: ftcmc.INPUTS = t_s, dt_s, p q r measured, phi theta psi measured, Va alpha beta, the reference and its rate
        e = [x[11] - x[5], x[12] - x[6], wrap_pi(x[13] - x[7])]
        acc = [self.kp * e[i] - self.kd * x[2 + i] for i in range(3)]
        cmd = []
        for i in range(3):
            g = self.G[i]
            u = self.trim[i] + (g[0] * acc[0] + g[1] * acc[1] + g[2] * acc[2])
            cmd.append(min(max(u, -self.limit[i]), self.limit[i]))
        return np.array(cmd)

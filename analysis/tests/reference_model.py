"""An independent implementation of Beard & McLain's equations (ch. 3-4) in Euler-angle form, for
cross-checking ftcmc's C++ plant. It shares no code with it: it reads the aircraft INI with
configparser and writes the equations out again from the book."""
import configparser
import math

import numpy as np


def load_aircraft(path):
    cp = configparser.ConfigParser(inline_comment_prefixes=("#",), comment_prefixes=("#",))
    cp.optionxform = str
    cp.read(path)
    P = {}
    for sec in cp.sections():
        for k, v in cp[sec].items():
            try:
                P[k] = float(v)
            except ValueError:
                P[k] = v
    return P


def propulsion(P, Va, dt):
    if P["model"] == "simple":
        T = 0.5 * P["rho"] * P["S_prop"] * P["C_prop"] * ((P["k_motor"] * dt) ** 2 - Va ** 2)
        Q = P["k_T_p"] * (P["k_Omega"] * dt) ** 2
        return T, Q
    rho, D = P["rho"], P["D_prop"]
    V_in = P["V_max"] * dt
    a = rho * D ** 5 * P["C_Q0"] / (2 * math.pi) ** 2
    b = rho * D ** 4 * P["C_Q1"] * Va / (2 * math.pi) + P["KQ"] ** 2 / P["R_motor"]
    c = rho * D ** 3 * P["C_Q2"] * Va ** 2 - P["KQ"] * V_in / P["R_motor"] + P["KQ"] * P["i0"]
    Om = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    J = 2 * math.pi * Va / (Om * D)
    CT = P["C_T2"] * J ** 2 + P["C_T1"] * J + P["C_T0"]
    CQ = P["C_Q2"] * J ** 2 + P["C_Q1"] * J + P["C_Q0"]
    n = Om / (2 * math.pi)
    return rho * n ** 2 * D ** 4 * CT, rho * n ** 2 * D ** 5 * CQ


def forces_moments(P, x, d):
    """x = [pn,pe,pd,u,v,w,phi,theta,psi,p,q,r], d = [de,da,dr,dt]; no wind."""
    _, _, _, u, v, w, phi, th, _, p, q, r = x
    de, da, dr, dt = d
    Va = math.sqrt(u * u + v * v + w * w)
    alpha = math.atan2(w, u)
    beta = math.asin(v / Va)
    M, a0 = P["M"], P["alpha0"]
    sig = (1 + math.exp(-M * (alpha - a0)) + math.exp(M * (alpha + a0))) / (
        (1 + math.exp(-M * (alpha - a0))) * (1 + math.exp(M * (alpha + a0))))
    sgn = (alpha > 0) - (alpha < 0)
    CL = (1 - sig) * (P["C_L_0"] + P["C_L_alpha"] * alpha) + sig * 2 * sgn * math.sin(alpha) ** 2 * math.cos(alpha)
    AR = P["b"] ** 2 / P["S_wing"]
    if P.get("drag_model", "quadratic") == "linear":
        CD = P["C_D_0"] + P["C_D_alpha"] * alpha
    else:
        CD = P["C_D_p"] + (P["C_L_0"] + P["C_L_alpha"] * alpha) ** 2 / (math.pi * P["e"] * AR)
    qbar = 0.5 * P["rho"] * Va ** 2
    S, b, c = P["S_wing"], P["b"], P["c"]
    Lift = qbar * S * (CL + P["C_L_q"] * c * q / (2 * Va) + P["C_L_delta_e"] * de)
    Drag = qbar * S * (CD + P["C_D_q"] * c * q / (2 * Va) + P["C_D_delta_e"] * de)
    T, Q = propulsion(P, Va, dt)
    mg = P["mass"] * P["gravity"]
    fx = -mg * math.sin(th) - Drag * math.cos(alpha) + Lift * math.sin(alpha) + T
    fy = mg * math.cos(th) * math.sin(phi) + qbar * S * (
        P["C_Y_0"] + P["C_Y_beta"] * beta + P["C_Y_p"] * b * p / (2 * Va) + P["C_Y_r"] * b * r / (2 * Va)
        + P["C_Y_delta_a"] * da + P["C_Y_delta_r"] * dr)
    fz = mg * math.cos(th) * math.cos(phi) - Drag * math.sin(alpha) - Lift * math.cos(alpha)
    l = qbar * S * b * (P["C_ell_0"] + P["C_ell_beta"] * beta + P["C_ell_p"] * b * p / (2 * Va)
                        + P["C_ell_r"] * b * r / (2 * Va) + P["C_ell_delta_a"] * da + P["C_ell_delta_r"] * dr) - Q
    m = qbar * S * c * (P["C_m_0"] + P["C_m_alpha"] * alpha + P["C_m_q"] * c * q / (2 * Va) + P["C_m_delta_e"] * de)
    n = qbar * S * b * (P["C_n_0"] + P["C_n_beta"] * beta + P["C_n_p"] * b * p / (2 * Va)
                        + P["C_n_r"] * b * r / (2 * Va) + P["C_n_delta_a"] * da + P["C_n_delta_r"] * dr)
    return np.array([fx, fy, fz]), np.array([l, m, n]), (Va, alpha, beta)


def derivatives(P, x, F, Mo):
    _, _, _, u, v, w, phi, th, psi, p, q, r = x
    cph, sph, cth, sth, cps, sps = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th), math.cos(psi), math.sin(psi)
    R = np.array([[cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps],
                  [cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps],
                  [-sth, sph * cth, cph * cth]])
    pos_dot = R @ np.array([u, v, w])
    m = P["mass"]
    ud = r * v - q * w + F[0] / m
    vd = p * w - r * u + F[1] / m
    wd = q * u - p * v + F[2] / m
    phid = p + sph * math.tan(th) * q + cph * math.tan(th) * r
    thd = cph * q - sph * r
    psid = sph / cth * q + cph / cth * r
    Jx, Jy, Jz, Jxz = P["Jx"], P["Jy"], P["Jz"], P["Jxz"]
    G = Jx * Jz - Jxz ** 2
    G1 = Jxz * (Jx - Jy + Jz) / G
    G2 = (Jz * (Jz - Jy) + Jxz ** 2) / G
    G3, G4 = Jz / G, Jxz / G
    G5, G6 = (Jz - Jx) / Jy, Jxz / Jy
    G7 = ((Jx - Jy) * Jx + Jxz ** 2) / G
    G8 = Jx / G
    l, mm, n = Mo
    pd = G1 * p * q - G2 * q * r + G3 * l + G4 * n
    qd = G5 * p * r - G6 * (p * p - r * r) + mm / Jy
    rd = G7 * p * q - G1 * q * r + G4 * l + G8 * n
    return np.array([*pos_dot, ud, vd, wd, phid, thd, psid, pd, qd, rd])


def f(P, x, d):
    F, M, _ = forces_moments(P, x, d)
    return derivatives(P, x, F, M)


def rk4(P, x, d, h):
    k1 = f(P, x, d)
    k2 = f(P, x + 0.5 * h * k1, d)
    k3 = f(P, x + 0.5 * h * k2, d)
    k4 = f(P, x + h * k3, d)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

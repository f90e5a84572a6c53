"""Independent check of the peak-optimal design for a moving start (no closed forms).

Used by `moving_rotorcraft_matches_an_independent_integration` in tests.rs: the paper's
2 kg rotorcraft (mu = 12.5 m/s^2, Delta = 0, omega = 0.5 m/s), from rest and from starts
up to v0 = 0.1 m/s. The impulse responses of the linear error system at alpha = 1,
beta = w/4 are integrated with exact steps e^{A dt} (a Taylor series), their norms
taken by the trapezoid rule; at (alpha, w alpha^2/4) they are time-scaled
(int|h_ew| = N_ew/alpha, sup|h_ed| = S_ed/alpha, int|h_vw| = N_vw), and both conditions
of the peak certificate are checked directly on a brute-force grid of (w, alpha).

Run: python3 independent_check.py   (pure Python, about 10 s)
"""
import math


def expm2(a, dt):
    """e^{A dt} for a 2x2 matrix A, by its Taylor series (dt small)."""
    m = [[1.0, 0.0], [0.0, 1.0]]
    term = [[1.0, 0.0], [0.0, 1.0]]
    for k in range(1, 30):
        term = [[(term[i][0] * a[0][j] + term[i][1] * a[1][j]) * dt / k for j in range(2)]
                for i in range(2)]
        m = [[m[i][j] + term[i][j] for j in range(2)] for i in range(2)]
    return m


def norms(w, dt=0.004):
    """(int|h_ew|, int|h_vw|, sup|h_ed|) at alpha = 1, beta = w/4.

    State (e, v): e' = -v, v' = beta e - v. A unit impulse of the virtual agent's speed
    starts (e, v) = (1, 0): e is h_ew, v is h_vw. One of the disturbance (or of v(0))
    starts (0, 1): e is h_ed.
    """
    beta = w / 4.0
    step = expm2([[0.0, -1.0], [beta, -1.0]], dt)
    disc = 1.0 - w
    rate = 0.5 * (1.0 - math.sqrt(disc)) if disc > 0 else 0.5
    n = int(40.0 / rate / dt) + 1
    e1, v1, e2, v2 = 1.0, 0.0, 0.0, 1.0
    iew = ivw = sup_ed = 0.0
    pe1, pv1 = 1.0, 0.0
    for _ in range(n):
        e1, v1 = step[0][0] * e1 + step[0][1] * v1, step[1][0] * e1 + step[1][1] * v1
        e2, v2 = step[0][0] * e2 + step[0][1] * v2, step[1][0] * e2 + step[1][1] * v2
        a1, b1 = abs(e1), abs(v1)
        iew += 0.5 * (pe1 + a1) * dt
        ivw += 0.5 * (pv1 + b1) * dt
        pe1, pv1 = a1, b1
        sup_ed = max(sup_ed, abs(e2))
    return iew, ivw, sup_ed


def best(mu, omega, v0, ws, alphas):
    """The least eps_pp over the grid where sup W < v_bar and eps_pp < eps_bar (Delta = 0)."""
    top = None
    for w in ws:
        new, nvw, s = norms(w)
        for a in alphas:
            beta = w * a * a / 4.0
            eps = omega * new / a + v0 * s / a
            speed = omega * nvw + v0
            if speed < mu / (2 * a) and eps < mu / (2 * beta):
                if top is None or eps < top[0]:
                    top = (eps, a, beta, w)
    return top


if __name__ == "__main__":
    ws = [1.5 + 3.0 * k / 300 for k in range(301)]
    alphas = [5 + 10 * k / 20000 for k in range(20001)]
    for v0 in [0.0, 0.1]:
        eps, a, b, w = best(12.5, 0.5, v0, ws, alphas)
        print(f"v0 = {v0}: eps_pp* <= {eps:.7f} m at alpha = {a:.4f}, beta = {b:.3f}, w = {w:.3f}")

"""Cross-check of the foundation dynamics by an independent integrator (issue #12).

The implicit midpoint rule with a semismooth-Newton active set on
``M a + C v + K q = f(t) + sum_i H_i^T max(0, -(k_i y_i + c_i u_i))`` (vertical motion,
no friction; its own Simpson slots, Hermite rows, springs and critical dashpots, only
K, M, C taken from ``make_setup``), against ``simulate_voltages`` on the same mesh and
step: the paper robot's forward gait at 10 Hz on ``Foundation(1e9)`` from the run's
initial state. Measured (20 ms, 20 us): 5.6e-5 nm apart at theta = 1/2 (round-off:
the LCP is the midpoint rule's contact law), 40 nm at theta = 0.505 (the scheme's
damping), heights -1 um .. 2.8 mm.

    PYTHONPATH=src python bench/study_dyn_foundation_xcheck.py [DURATION_S] [DT_S]
"""

import sys
import time

import numpy as np

from piezocrawl import load_robot
from piezocrawl._dyn_drive import gait_voltages
from piezocrawl._dyn_setup import initial_state, make_setup
from piezocrawl.dynamics import simulate_voltages
from piezocrawl.gait import load_gait
from piezocrawl.ground import Foundation


def hermite(t, L):
    return np.array([1 - 3 * t * t + 2 * t**3, L * (t - 2 * t * t + t**3),
                     3 * t * t - 2 * t**3, L * (-t * t + t**3)])


def slots(robot, m):
    """Rows, springs and critical dashpots of the nodes and element middles."""
    n, nodes = m.ndof, m.nodes
    he = np.diff(nodes)
    ml = np.asarray(robot.table.mass_per_length, float)[m.piece_of]
    rows, w, mm = [], [], []
    for i in range(nodes.size):
        r = np.zeros(n)
        r[2 * i] = 1.0
        rows.append(r)
        w.append((he[i - 1] / 6 if i else 0) + (he[i] / 6 if i < he.size else 0))
        mm.append((ml[i - 1] * he[i - 1] / 6 if i else 0)
                  + (ml[i] * he[i] / 6 if i < he.size else 0) + m.node_mass[i])
    for e in range(he.size):
        r = np.zeros(n)
        r[2 * e:2 * e + 4] = hermite(0.5, he[e])
        rows.append(r)
        w.append(4 * he[e] / 6)
        mm.append(ml[e] * 4 * he[e] / 6)
    k = 1e9 * robot.width * np.array(w)
    return np.array(rows), k, 2 * np.sqrt(k * np.array(mm))


def midpoint(setup, volt, q, v, h, steps, H, k, c):
    m = setup.model
    M, C, K = m.M, setup.C, m.K
    fc0 = m.f_gravity * setup.g_normal + m.f_residual
    out = [q[0::2].copy()]
    f_old = fc0 + m.F_V @ volt(0.0)
    for s in range(steps):
        f_new = fc0 + m.F_V @ volt((s + 1) * h)
        fm = 0.5 * (f_old + f_new)
        act = (-(k * (H @ q) + c * (H @ v))) > 0
        for _ in range(50):
            Ha = H[act]
            Kt = K + (Ha.T * k[act]) @ Ha
            Ct = C + (Ha.T * c[act]) @ Ha
            A = M + h / 2 * Ct + h * h / 4 * Kt
            vn = np.linalg.solve(A, M @ v + h * (fm - Ct @ (v / 2) - Kt @ (q + h / 4 * v)))
            qm, vm = q + h / 4 * (v + vn), 0.5 * (v + vn)
            new = (-(k * (H @ qm) + c * (H @ vm))) > 0
            if np.array_equal(new, act):
                break
            act = new
        q, v, f_old = q + h * 0.5 * (v + vn), vn, f_new
        out.append(q[0::2].copy())
    return np.array(out)


def main():
    t_end = float(sys.argv[1]) if len(sys.argv) > 1 else 0.02
    h = float(sys.argv[2]) if len(sys.argv) > 2 else 2e-5
    robot, ground = load_robot("paper"), Foundation(1e9)
    states = np.asarray(load_gait(robot, "forward").states, float)
    setup = make_setup(robot, masses=(), ground=ground, damping=robot.damping,
                       restitution=0.0, incline_deg=0.0, mu=0.3, mu_static=None, clamp=None,
                       max_element_length=5e-3, theta=0.5)

    def volt(t):
        return gait_voltages(states, 10.0, np.atleast_1d(t), "ramp", 0.25)[0]

    q0, v0 = initial_state(setup, robot, None, states[-1], (), ground, None, True)
    steps = round(t_end / h)
    t0 = time.process_time()
    Y = midpoint(setup, volt, q0.copy(), v0.copy(), h, steps, *slots(robot, setup.model))
    print(f"midpoint dt {h:.0e}: {time.process_time() - t0:.1f} s CPU")
    for theta in (0.5, 0.505):
        r = simulate_voltages(robot, volt, t_end, h, ground=ground, initial=(q0, v0),
                              theta=theta, frames=steps, restitution=0.0)
        d = np.abs(r.heights - Y)
        print(f"  theta {theta}: max |dy| {d.max() * 1e9:.3g} nm, at the end "
              f"{d[-1].max() * 1e9:.3g} nm; heights {Y.min() * 1e6:.2f}..{Y.max() * 1e6:.2f} um")


if __name__ == "__main__":
    main()

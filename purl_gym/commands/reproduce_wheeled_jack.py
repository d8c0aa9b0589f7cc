"""``purl-gym reproduce wheeled-jack``: J J^T singular everywhere, D regular (eq. 5)."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import bounded_int, positive_number, seed

DESCRIPTION = """\
The measures paper's motivating example (eq. 5): a unicycle with a vertical jack,
q1' = u1 cos q3, q2' = u1 sin q3, q3' = u2, x' = v, output (q1, q2, x).

1. The classical Jacobian J = [dk/dq G, dk/dx] (eq. 3) gives a singular J J^T (eq. 4) at every
   state (checked at --states random states).
2. The endogenous dexterity matrix D is regular for suitable controls, although it is
   singular at rest (the linearisation cannot move sideways there).
3. D against its closed form for constant controls u = (u1, 0, 0) from the origin:
   D = diag(T, u1^2 T^3 / 3, T), agility = |u1| T^(5/2) / sqrt 3.
"""

CONFIGURATIONS = (
    ("at rest", (0.0, 0.0, 0.0), 0),
    ("straight ahead", (0.5, 0.0, 0.0), 0),
    ("turning, jack rising", (0.5, 0.4, 0.2), 0),
    ("band-limited (k = 1)", (0.5, 0.1, 0.2, 0.3, -0.2, 0.1, 0.2, 0.0, 0.1), 1),
)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--horizon", type=positive_number, default=2.0, help="T in seconds (default 2)")
    parser.add_argument("--states", type=bounded_int(1), default=10000,
                        help="random states at which J J^T is checked (default 10000)")
    parser.add_argument("--u1", type=float, default=0.5,
                        help="forward speed of the closed-form check (default 0.5)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the random states")


def run(args: argparse.Namespace) -> dict:
    import math

    import numpy as np

    from purl_gym.metrics.band_limited import BandLimitedControl
    from purl_gym.metrics.endogenous import dexterity, measures_from_dexterity
    from purl_gym.metrics.manipulability import manipulability
    from purl_gym.metrics.systems import WheeledJack

    jack = WheeledJack()
    horizon = args.horizon
    states = np.random.default_rng(args.seed).uniform(-10, 10, size=(args.states, 4))
    jac = jack.classical_jacobian(states)
    jjt = jac @ np.swapaxes(jac, -1, -2)
    classical = {
        "states": args.states,
        "max_abs_det_JJT": float(np.max(np.abs(np.linalg.det(jjt)))),
        "max_manipulability": float(np.max(manipulability(jac))),
        "max_rank": int(np.max(np.linalg.matrix_rank(jjt))),
    }
    print(f"classical J J^T (eq. 4) at {args.states} random states: max |det| = "
          f"{classical['max_abs_det_JJT']:.3g}, rank <= {classical['max_rank']} of 3")

    configurations = []
    print(f"\nendogenous measures, T = {horizon:g} s, from the origin")
    print(f"{'configuration':<24} {'controls':<44} {'agility':>10} {'kappa':>8} {'sqrt det JJ^T(z(T))':>20}")
    for name, coefficients, harmonics in CONFIGURATIONS:
        ctrl = BandLimitedControl.from_vector(coefficients, 3, horizon)
        dex = dexterity(jack, ctrl)
        meas = measures_from_dexterity(dex.dexterity_matrix, dex.platform_dexterity,
                                       dex.mobility_matrix)
        entry = {"name": name, "controls": list(coefficients), "harmonics": harmonics,
                 "agility": float(meas.agility), "kappa": float(meas.kappa),
                 "mobility": float(meas.mobility), "reliable": bool(meas.reliable),
                 "dexterity_matrix": dex.dexterity_matrix.tolist(),
                 "jacobian_manipulability": float(manipulability(
                     jack.classical_jacobian(dex.final_state)))}
        configurations.append(entry)
        print(f"{name:<24} {coefficients!s:<44} {entry['agility']:>10.4g} "
              f"{entry['kappa']:>8.4g} {entry['jacobian_manipulability']:>20.3g}")

    u1 = args.u1
    ctrl = BandLimitedControl.constant([u1, 0.0, 0.0], horizon)
    closed = np.diag([horizon, u1**2 * horizon**3 / 3, horizon])
    errors = {}
    for method in ("quadrature", "dop853"):
        errors[method] = float(np.max(np.abs(dexterity(jack, ctrl, method=method)
                                             .dexterity_matrix - closed)))
    agility = float(measures_from_dexterity(dexterity(jack, ctrl).dexterity_matrix).agility)
    closed_agility = abs(u1) * horizon**2.5 / math.sqrt(3)
    print(f"\nclosed form, u = ({u1:g}, 0, 0): D = diag(T, u1^2 T^3/3, T) = "
          f"diag({horizon:g}, {closed[1, 1]:.6g}, {horizon:g})")
    print(f"max |D - closed form|: quadrature {errors['quadrature']:.2e}, "
          f"DOP853 {errors['dop853']:.2e}; agility {agility:.10g} vs |u1| T^2.5 / sqrt 3 = "
          f"{closed_agility:.10g}")
    return {
        "classical": classical,
        "configurations": configurations,
        "closed_form": {"u1": u1, "T": horizon, "D": closed.tolist(), "max_abs_error": errors,
                        "agility": agility, "agility_closed_form": closed_agility},
    }

"""``purl-gym measures``: the endogenous measures of one configuration of a system."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import bounded_int
from purl_gym.metrics.band_limited import BandLimitedControl
from purl_gym.metrics.endogenous import dexterity, measures_from_dexterity
from purl_gym.metrics.manipulability import manipulability
from purl_gym.metrics.mk import make_system

DESCRIPTION = """\
Endogenous performance measures (measures paper, section 3) of one band-limited configuration:
the dexterity matrix D (eqs. 22, 28), the agility sqrt(det D) (31), the mobility (33), the
condition number kappa = sqrt(lambda_min / lambda_max) (35) with its inverse cond2, the
distortion tr D (37) and the agility ellipsoid's half-axes and directions, next to the
classical sqrt(det J J^T) of the Jacobian (3) at the start state.

--controls lists the coefficients of eq. (42) input by input, the platform's controls first
and then the joint velocities, each input as (c_i0, c_i1, c_i2, ...) with --harmonics k
sine/cosine pairs; missing trailing coefficients are 0. Inputs:
  wheeled-jack: u1 (forward speed), u2 (yaw rate), v (jack speed)
  purl2:        nu, omega, nu_z, qdot1..qdot5 (the kinematic PURL-II)
  mk:           u1, u2 (wheel torques)
"""


def _floats(text: str | None, name: str) -> list[float]:
    if text is None or not text.strip():
        return []
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"--{name} must be comma-separated numbers, got {text!r}") from None


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--system", required=True, choices=("wheeled-jack", "mk", "purl2"),
                        help="the system whose measures are computed")
    parser.add_argument("--controls", default="",
                        help="band-limited coefficients, platform controls first (missing: 0)")
    parser.add_argument("--horizon", type=float, default=1.0, help="T in seconds (default 1)")
    parser.add_argument("--kind", choices=("kinematic", "compliance", "admittance"), default=None,
                        help="kinematic (wheeled-jack, purl2) or compliance / admittance (mk); "
                             "default: kinematic, for mk compliance")
    parser.add_argument("--harmonics", type=int, default=0, help="k of eq. (42) (default 0)")
    parser.add_argument("--omega", type=float, default=None,
                        help="fundamental frequency in rad/s (default 2 pi / T)")
    parser.add_argument("--start", default=None,
                        help="initial state, comma-separated (default: the system's)")
    parser.add_argument("--params", default="purl2", help="PURL-II parameter set (purl2 only)")
    parser.add_argument("--output", choices=("position", "pose"), default="position",
                        help="PURL-II output (purl2 only)")
    parser.add_argument("--method", default="auto",
                        choices=("auto", "dop853", "rk4", "quadrature"),
                        help="Gramian integrator (default: quadrature where it applies)")
    parser.add_argument("--steps", type=bounded_int(1), default=None,
                        help="integration steps or quadrature panels (default: from the step size)")


def run(args: argparse.Namespace) -> dict:
    import numpy as np

    options = {"params": args.params, "output": args.output} if args.system == "purl2" else {}
    system = make_system(args.system, args.kind, **options)
    if args.harmonics < 0:
        raise ValueError(f"--harmonics must be >= 0, got {args.harmonics}")
    size = system.input_dim * (2 * args.harmonics + 1)
    given = _floats(args.controls, "controls")
    if len(given) > size:
        raise ValueError(f"--controls has {len(given)} coefficients; the {system.name} system "
                         f"with k = {args.harmonics} takes at most {size} "
                         f"({system.input_dim} inputs x {2 * args.harmonics + 1})")
    vector = np.zeros(size)
    vector[:len(given)] = given
    control = BandLimitedControl.from_vector(vector, system.input_dim, args.horizon, args.omega)
    start = _floats(args.start, "start")
    z0 = system.check_state(start) if start else system.initial_state()
    dex = dexterity(system, control, z0, method=args.method, steps=args.steps)
    meas = measures_from_dexterity(dex.dexterity_matrix, dex.platform_dexterity,
                                   dex.mobility_matrix)
    result = meas.as_dict()
    result.update(
        system=system.name,
        kind=getattr(system, "output_kind", "kinematic"),
        horizon=args.horizon,
        controls=vector.tolist(),
        inputs=list(system.input_names),
        outputs=list(system.output_names),
        start_state=z0.tolist(),
        final_state=dex.final_state.tolist(),
        jacobian_manipulability=float(manipulability(system.classical_jacobian(z0))),
    )
    np.set_printoptions(precision=6, suppress=False)
    print(f"{system.name} ({result['kind']}), T = {args.horizon:g} s, inputs "
          f"{', '.join(system.input_names)}, outputs {', '.join(system.output_names)}")
    print(f"controls           {np.array2string(vector, separator=', ')}")
    print(f"dexterity matrix D\n{np.asarray(result['dexterity_matrix'])}")
    print(f"agility            {result['agility']:.6g}   (sqrt det D, eq. 31)")
    print(f"mobility           {result['mobility']:.6g}   (platform only, eq. 33)")
    print(f"condition number   {result['condition_number']:.6g}   (kappa = sqrt(lmin/lmax), "
          f"eq. 35; cond2 = {result['cond2']:.6g})")
    print(f"distortion         {result['distortion']:.6g}   (tr D, eq. 37)")
    print(f"ellipsoid axes     {np.array2string(np.asarray(result['axes']), separator=', ')}")
    print(f"sqrt det J J^T     {result['jacobian_manipulability']:.6g}   (classical, eq. 3-4, "
          "at the start state)")
    if not result["reliable"]:
        print("warning: D is not resolved in double precision; the measures are unreliable")
    return result

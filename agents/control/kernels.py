"""Straight-line Python for the planner's inner loop: the cost (29) and the Newton system.

Once a planning problem's arm geometry is fixed (which links have length, which planned joints
tilt each link), the position term of the cost (29), its gradient (23) and its exact Hessian
are one fixed arithmetic expression of ``(beta, q2..q_m)``. :func:`position_kernel` writes that
expression as a single straight-line function, compiles it once per geometry and takes a
problem's numbers (link lengths and offsets, target, weights, lift range) as closure
constants. :func:`cholesky_kernel` does the same for the Cholesky solve of an ``n x n``
system. On Python floats, straight-line code runs several times faster than the same
arithmetic in loops over lists: for the experiment-sized problem (three links, four variables)
1.6 against 6.5 us for the position term with its Hessian, 1.0 against 2.9 us without, and 0.8
against 4.2 us for the 4 x 4 solve; the fast solver spends most of its time in these two.

Symmetric matrices are packed by rows of their lower triangle: entry ``(i, j)``, ``j <= i``,
sits at :func:`packed` ``(i, j) = i (i + 1) / 2 + j``.

The position term (docs/papers/purl2.md §4.7). The heading and the waist act about the same axis: with
``beta = theta + q1`` the point of action is ``P = (rho cos beta, rho sin beta, h)``, where
``(rho, h - d1) = sum_j L_j (cos phi_j, sin phi_j)`` are the arm's reach and height and
``phi_j = phi0_j + sum_a c_ja q_a`` is link ``j``'s elevation. So::

    F = (X_t,d - X_m,i - P)^T W_p (X_t,d - X_m,i - P) + mu s^2

depends on ``beta`` and the shape joints only (``s``: the reconstructed lift height's distance
outside the lift range). With ``u = W_p (X_t,d - X_m,i - P)``, ``u_along = u . (cos beta,
sin beta)``, ``u_across = u . (-sin beta, cos beta)`` and ``g_z = 2 u_z + 2 mu s``, for shape
joints ``a, b``::

    dF/dbeta        = -2 rho u_across
    dF/dq_a         = -2 u_along rho_a - g_z h_a
    d2F/dbeta2      = 2 rho (rho (w_x sin^2 + w_y cos^2) + u_along)
    d2F/dbeta dq_a  = 2 rho_a (rho (w_y - w_x) sin cos - u_across)
    d2F/dq_a dq_b   = 2 (w_x cos^2 + w_y sin^2) rho_a rho_b + 2 (w_z + mu [s != 0]) h_a h_b
                      + sum_j (2 u_along L_j cos phi_j + g_z L_j sin phi_j) c_ja c_jb

with ``rho_a = -sum_j c_ja L_j sin phi_j`` and ``h_a = sum_j c_ja L_j cos phi_j``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence

__all__ = ["Link", "cholesky_kernel", "packed", "position_kernel"]

Link = tuple[tuple[int, float], ...]
"""A link's elevation terms ``((a, c_ja), ...)``: shape joint ``a`` (0 for q2) tilts it by
``c_ja`` per radian."""


def packed(i: int, j: int) -> int:
    """Index of entry ``(i, j)``, ``j <= i``, of a symmetric matrix packed by lower rows."""
    return i * (i + 1) // 2 + j


def _compile(source: str, name: str) -> Callable:
    namespace = {"cos": math.cos, "sin": math.sin, "sqrt": math.sqrt}
    exec(compile(source, f"<planner kernel {name}>", "exec"), namespace)
    function = namespace[name]
    function.source = source  # the generated code, for reading and debugging
    return function


def _sum(terms: Sequence[tuple[float, str]], start: str = "") -> str:
    """``start + c1 x1 + c2 x2 ...`` as source, left to right, unit coefficients as signs."""
    out = start
    for c, name in terms:
        sign, scale = ("-", -c) if c < 0 else ("+", c)
        term = name if scale == 1.0 else f"{scale!r} * {name}"
        out = f"{out} {sign} {term}" if out else (term if sign == "+" else f"-{term}")
    return out or "0.0"


@functools.lru_cache(maxsize=64)
def position_kernel(links: tuple[Link, ...], shape_joints: int, lift: bool) -> Callable:
    """Factory of the position term of (29) for one arm geometry (see the module docstring).

    Parameters
    ----------
    links
        Every link of non-zero length, as its elevation terms over the shape joints.
    shape_joints
        Number of shape joints ``q2..`` the kernel takes (each link's terms index them).
    lift
        Whether the lift-range penalty ``mu s^2`` is part of the cost.

    Returns
    -------
    Callable
        ``factory(lengths, offsets, d1, target, weights, lift_range, goal_z, mu)`` returning
        ``position(y, hessian)`` for ``y = [beta, q2, ...]``, which returns ``(F, dF, s,
        X_m,f - X_m,i, d2F packed or None)``: gradient and Hessian over ``y``, and the
        platform displacement ``X_t,d - X_m,i - P`` of the reconstruction (25).
    """
    s = shape_joints
    q = [f"q{a}" for a in range(s)]
    coefficients = [dict(terms) for terms in links]  # per link: shape joint -> c_ja
    body = [f"beta, {', '.join(q)}, = y" if s else "beta, = y"]
    for j, terms in enumerate(links):
        body += [f"phi = {_sum([(c, q[a]) for a, c in terms], f'phi0_{j}')}",
                 f"c_{j} = length_{j} * cos(phi)", f"s_{j} = length_{j} * sin(phi)"]
    body += [f"rho = {' + '.join(f'c_{j}' for j in range(len(links))) or '0.0'}",
             f"h = d1 + {' + '.join(f's_{j}' for j in range(len(links))) or '0.0'}"]
    for a in range(s):
        tilting = [(c[a], j) for j, c in enumerate(coefficients) if a in c]
        body += [f"rho_{a} = {_sum([(-c, f's_{j}') for c, j in tilting])}",
                 f"h_{a} = {_sum([(c, f'c_{j}') for c, j in tilting])}"]
    body += ["cb, sb = cos(beta), sin(beta)",
             "dx, dy, dz = tx - rho * cb, ty - rho * sb, tz - h",
             "ux, uy, uz = wx * dx, wy * dy, wz * dz"]
    if lift:
        body += ["lift = goal_z - h",
                 "excess = lift - low if lift < low else lift - high if lift > high else 0.0",
                 "value = ux * dx + uy * dy + uz * dz + mu * excess * excess",
                 "g_z = 2.0 * uz + 2.0 * mu * excess"]
    else:
        body += ["excess = 0.0", "value = ux * dx + uy * dy + uz * dz", "g_z = 2.0 * uz"]
    body += ["along, across = ux * cb + uy * sb, uy * cb - ux * sb",
             "two_along = 2.0 * along",
             "grad = [-2.0 * rho * across"
             + "".join(f", -two_along * rho_{a} - g_z * h_{a}" for a in range(s)) + "]",
             "if not hessian:",
             "    return value, grad, excess, (dx, dy, dz), None",
             "c2, s2 = cb * cb, sb * sb",
             "reach_weight = 2.0 * (wx * c2 + wy * s2)",
             "height_weight = 2.0 * (wz + (mu if excess != 0.0 else 0.0))",
             "cs = cb * sb",
             "mixed = 2.0 * (rho * (wy - wx) * cs - across)"]
    for j, terms in enumerate(links):
        if terms:
            body.append(f"kappa_{j} = two_along * c_{j} + g_z * s_{j}")
    entries = ["2.0 * rho * (rho * (wx * s2 + wy * c2) + along)"]
    for a in range(s):
        entries.append(f"rho_{a} * mixed")
        for b in range(a + 1):
            curvature = [(c[a] * c[b], f"kappa_{j}") for j, c in enumerate(coefficients)
                         if a in c and b in c]
            entries.append(_sum(curvature, f"reach_weight * rho_{a} * rho_{b}"
                                           f" + height_weight * h_{a} * h_{b}"))
    body.append("return value, grad, excess, (dx, dy, dz), [" + ", ".join(entries) + "]")
    constants = [f"length_{j}, phi0_{j} = lengths[{j}], offsets[{j}]" for j in range(len(links))]
    constants += ["tx, ty, tz = target", "wx, wy, wz = weights",
                  "low, high = lift_range if lift_range is not None else (0.0, 0.0)"]
    source = "\n".join(
        ["def factory(lengths, offsets, d1, target, weights, lift_range, goal_z, mu):",
         *(f"    {line}" for line in constants),
         "    def position(y, hessian):",
         *(f"        {line}" for line in body),
         "    return position"])
    return _compile(source, "factory")


@functools.lru_cache(maxsize=16)
def cholesky_kernel(size: int) -> Callable[[Sequence[float], Sequence[float], float],
                                           list[float] | None]:
    """``solve(a, b, shift)``: ``x`` with ``(A + shift I) x = b`` by Cholesky, for a packed
    symmetric ``size x size`` matrix ``a``; ``None`` when ``A + shift I`` is not positive
    definite."""
    n = size
    low = [[f"l{i}_{j}" for j in range(i + 1)] for i in range(n)]
    a = ", ".join(f"a{i}_{j}" for i in range(n) for j in range(i + 1))
    body = [f"{a}, = a", f"{', '.join(f'b{i}' for i in range(n))}, = b"]
    for i in range(n):
        for j in range(i):
            products = "".join(f" - {low[i][k]} * {low[j][k]}" for k in range(j))
            body.append(f"{low[i][j]} = (a{i}_{j}{products}) / {low[j][j]}")
        squares = "".join(f" - {low[i][k]} * {low[i][k]}" for k in range(i))
        body += [f"d = a{i}_{i} + shift{squares}", "if d <= 0.0:", "    return None",
                 f"{low[i][i]} = sqrt(d)"]
    for i in range(n):  # forward substitution, L y = b
        products = "".join(f" - {low[i][k]} * y{k}" for k in range(i))
        body.append(f"y{i} = (b{i}{products}) / {low[i][i]}")
    for i in reversed(range(n)):  # back substitution, L^T x = y
        products = "".join(f" - {low[k][i]} * x{k}" for k in range(i + 1, n))
        body.append(f"x{i} = (y{i}{products}) / {low[i][i]}")
    body.append(f"return [{', '.join(f'x{i}' for i in range(n))}]")
    source = "\n".join(["def solve(a, b, shift):", *(f"    {line}" for line in body)])
    return _compile(source, "solve")

"""SymPy derivation of the linearizing dynamic feedback, eqs. (12)-(24).

Everything here is *derived* from the reduced model (12) of the paper: the
output (13) is differentiated along the dynamics, the feedback (15) and the
compensator (17)-(18) are applied, and the fourth derivative is split into
``A(theta, xi) sigma + b``.  The printed forms live in :mod:`paper`; the book
compares the two.  The numeric library (:mod:`maps.flat`) lambdifies these very
expressions, so there is one source of truth.

All derivations are cached: the first call of :func:`derivation` takes a
fraction of a second, later calls are free, and importing this module does no
symbolic work.

Symbols
-------
``x, y, theta``           base of the last link and its orientation
``dx, dy, dtheta``        their rates
``xi, eta``               compensator state, (17)-(18)
``ax, ay``                Cartesian accelerations of the base, inputs of (12)
``sigma1, sigma2``        auxiliary inputs of (15) and (18)
``v1, v2``                new inputs of (21)-(22)
``K, g0``                 distance of the centre of percussion, gravity g0 = 9.81 cos(psi)
``Y[k][i]``               the k-th time derivative of the i-th output (k = 0..4)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

__all__ = [
    "K", "g0", "x", "y", "theta", "dx", "dy", "dtheta", "xi", "eta",
    "ax", "ay", "sigma1", "sigma2", "v1", "v2", "Y", "sgn",
    "rotation", "time_derivative", "trig_difference", "trig_equal", "reduced_model", "passive_link_acceleration",
    "Derivation", "derivation", "inverse_round_trip",
]

K = sp.Symbol("K", positive=True)
g0 = sp.Symbol("g_0", real=True)
x, y, theta = sp.symbols("x y theta", real=True)
dx, dy, dtheta = sp.symbols(r"\dot{x} \dot{y} \dot{\theta}", real=True)
xi, eta = sp.symbols("xi eta", real=True)
ax, ay = sp.symbols("a_x a_y", real=True)
sigma1, sigma2 = sp.symbols("sigma_1 sigma_2", real=True)
v1, v2 = sp.symbols("v_1 v_2", real=True)
#: ``Y[k][i]``: k-th derivative (k = 0..4) of output i (0: y1, 1: y2).
Y = tuple(
    tuple(sp.Symbol(f"y_{{{i + 1}}}^{{[{k}]}}", real=True) for i in range(2)) for k in range(5)
)
#: sign of rho, +1 or -1: the branch of the inverse map (23).
sgn = sp.Symbol(r"\operatorname{sign}\rho", real=True)


def rotation(angle):
    """Planar rotation matrix R(angle)."""
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, -s], [s, c]])


def time_derivative(expr, rates):
    """Total time derivative of ``expr`` along the vector field ``rates``.

    Parameters
    ----------
    expr : sympy expression or Matrix
        A function of the state symbols.
    rates : dict
        Maps each state symbol to its time derivative (an expression).
        Symbols not in ``rates`` are treated as constant.
    """
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(lambda e: time_derivative(e, rates))
    return sp.expand(sum(sp.diff(expr, s) * r for s, r in rates.items()))


def reduced_model():
    """Right-hand side of the PFL model (12): ``(ddx, ddy, ddtheta)`` in terms of ``(ax, ay)``."""
    return sp.Matrix([ax, ay, (sp.sin(theta) * ax - sp.cos(theta) * (ay + g0)) / K])


@lru_cache(maxsize=None)
def passive_link_acceleration():
    """``ddtheta`` of the last link from its own Lagrangian, not from (11)-(12).

    A link of mass ``m``, baricentral inertia ``I`` and centre of mass at ``d`` from its base,
    the base moving in the plane with accelerations ``(ax, ay)``, gravity ``g0`` along ``-y``,
    no torque at the passive joint.  Lagrange's equation for ``theta`` is solved for
    ``ddtheta`` and ``I`` eliminated through the distance of the centre of percussion,
    ``K = d + I / (m d)``.

    Returns
    -------
    sympy expression in ``theta, ax, ay, g0, K``
    """
    t = sp.Symbol("t", real=True)
    m, d = sp.symbols("m d", positive=True)
    inertia = sp.Symbol("I", positive=True)
    bx, by, th = (sp.Function(n)(t) for n in ("x", "y", "theta"))
    cx, cy = bx + d * sp.cos(th), by + d * sp.sin(th)
    lagrangian = (m * (sp.diff(cx, t)**2 + sp.diff(cy, t)**2) / 2 + inertia * sp.diff(th, t)**2 / 2
                  - m * g0 * cy)
    eq = sp.diff(sp.diff(lagrangian, sp.diff(th, t)), t) - sp.diff(lagrangian, th)
    ddth = sp.solve(eq, sp.diff(th, t, 2))[0]
    ddth = ddth.subs({sp.diff(bx, t, 2): ax, sp.diff(by, t, 2): ay}).subs(th, theta)
    return sp.simplify(ddth.subs(inertia, m * d * (K - d)))


@dataclass(frozen=True)
class Derivation:
    """The expressions of section 4, each derived from (12).

    Attributes
    ----------
    output : Matrix
        (13), the centre of percussion.
    d1 : Matrix
        (14), first derivative, function of the robot state.
    d2_in_a : Matrix
        Second derivative in terms of the accelerations ``(ax, ay)`` before (15).
    d2_input_matrix : Matrix
        The matrix multiplying ``(ax, ay)`` in ``d2_in_a``; it is singular.
    feedback : Matrix
        (15), ``(ax, ay) = R(theta) (xi + K dtheta^2, sigma2)``.
    ddtheta : sympy expression
        ``ddtheta`` under (15): ``-(sigma2 + g0 cos theta) / K``.
    d2 : Matrix
        (16), second derivative under (15).
    d3 : Matrix
        (19), third derivative with ``dxi = eta``.
    d4 : Matrix
        Fourth derivative with ``deta = sigma1``.
    A, b : Matrix
        ``R(theta)^T d4 = A sigma + b``.
    rho : sympy expression
        (20), ``-K det A``.
    control : Matrix
        (21), ``sigma = A^{-1} (R^T v - b)``.
    rho_squared_flat : sympy expression
        (24), ``rho^2`` in the flat coordinates.
    inverse : dict
        (23), symbol -> expression of the flat coordinates ``Y`` (and ``sgn``);
        ``theta`` is given as ``atan2``, and the later entries use the symbol
        ``theta`` (evaluate ``theta`` first).
    """

    output: sp.Matrix
    d1: sp.Matrix
    d2_in_a: sp.Matrix
    d2_input_matrix: sp.Matrix
    feedback: sp.Matrix
    ddtheta: sp.Expr
    d2: sp.Matrix
    d3: sp.Matrix
    d4: sp.Matrix
    A: sp.Matrix
    b: sp.Matrix
    rho: sp.Expr
    control: sp.Matrix
    rho_squared_flat: sp.Expr
    inverse: dict

    @property
    def flat(self):
        """Derivatives 0..3 of the output as functions of robot + compensator state."""
        return (self.output, self.d1, self.d2, self.d3)

    def on_state(self, expr):
        """``expr`` of the flat coordinates ``Y`` with each ``Y[k][i]`` replaced by its derived value in the state."""
        return expr.subs({Y[k][i]: self.flat[k][i] for k in range(4) for i in range(2)})


_C, _S = sp.symbols("_c _s", real=True)


def _canonical(e):
    """Canonical form modulo cos^2 + sin^2 = 1 (cos(theta) to at most the first power).

    A polynomial remainder in place of ``trigsimp``: as exact, 100 times faster,
    and it makes two equal expressions identical term by term.
    """
    e = sp.together(sp.expand(e).subs({sp.cos(theta): _C, sp.sin(theta): _S}))
    num, den = sp.fraction(e)
    pyth = _C**2 + _S**2 - 1
    num = sp.rem(sp.expand(num), pyth, _C)
    den = sp.rem(sp.expand(den), pyth, _C)
    out = sp.factor_terms(sp.expand(num)) / sp.factor_terms(sp.expand(den))
    return out.subs({_C: sp.cos(theta), _S: sp.sin(theta)})


def _trig_simplify(m):
    return m.applyfunc(_canonical)


def trig_difference(a, b):
    """``a - b`` in canonical form modulo the Pythagorean identity: exactly 0 (entrywise) iff ``a = b``."""
    if isinstance(a, sp.MatrixBase) or isinstance(b, sp.MatrixBase):
        return (sp.Matrix(a) - sp.Matrix(b)).applyfunc(_canonical)
    return _canonical(a - b)


def trig_equal(a, b):
    """True when ``a - b`` vanishes identically (modulo the Pythagorean identity)."""
    diff = trig_difference(a, b)
    return all(e == 0 for e in diff) if isinstance(diff, sp.MatrixBase) else diff == 0


@lru_cache(maxsize=None)
def derivation() -> Derivation:
    """Run the linearization algorithm of section 4 on (12), once per process."""
    c, s = sp.cos(theta), sp.sin(theta)
    R = rotation(theta)
    model = reduced_model()

    # (13): the centre of percussion, at distance K along the last link.
    h = sp.Matrix([x, y]) + K * sp.Matrix([c, s])
    # (14): kinematic rates only.
    kin = {x: dx, y: dy, theta: dtheta}
    d1 = time_derivative(h, kin)
    # Second derivative with the dynamics (12): the inputs (ax, ay) appear ...
    dyn = {**kin, dx: model[0], dy: model[1], dtheta: model[2]}
    d2_in_a = _trig_simplify(time_derivative(d1, dyn))
    M = d2_in_a.jacobian([ax, ay])  # ... through a singular matrix (rank one).
    # (15): an invertible input transformation that isolates the singular direction.
    feedback = R * sp.Matrix([xi + K * dtheta**2, sigma2])
    on_feedback = {ax: feedback[0], ay: feedback[1]}
    ddtheta = sp.simplify(model[2].subs(on_feedback))
    d2 = _trig_simplify(d2_in_a.subs(on_feedback))                        # (16)
    # (17)-(18): two integrators on the first channel, xi' = eta, eta' = sigma1.
    closed = {**kin, dx: feedback[0], dy: feedback[1], dtheta: ddtheta, xi: eta, eta: sigma1}
    d3 = _trig_simplify(time_derivative(d2, closed))                      # (19)
    d4 = _trig_simplify(time_derivative(d3, closed))
    # Split the rotated fourth derivative into A sigma + b.
    rot4 = _trig_simplify(R.T * d4)
    A = _trig_simplify(rot4.jacobian([sigma1, sigma2]))
    b = _trig_simplify(rot4 - A * sp.Matrix([sigma1, sigma2]))
    rho = sp.simplify(-K * A.det())                                       # (20)
    control = _trig_simplify(A.inv() * (R.T * sp.Matrix([v1, v2]) - b))  # (21)

    # (23): invert the flat coordinates.  From (16), R^T (ydd + g0 e2) = (rho, 0),
    # i.e. (ydd1, ydd2 + g0) = rho (cos theta, sin theta): a polar decomposition
    # whose angle is fixed up to pi by the sign of rho.
    Y0, Y1, Y2, Y3 = (sp.Matrix(Y[k]) for k in range(4))
    w = Y2 + sp.Matrix([0, g0])
    th = sp.atan2(sgn * w[1], sgn * w[0])
    rho_flat = (R.T * w)[0]                     # = rho, with theta given
    xi_flat = sp.expand(rho_flat - g0 * s)
    rot3 = R.T * Y3                             # = (eta + g0 c dtheta, rho dtheta) by (19)
    dtheta_flat = rot3[1] / rho_flat
    inverse = {                                 # evaluate in this order
        theta: th,
        xi: xi_flat,
        dtheta: dtheta_flat,
        eta: sp.expand(rot3[0] - g0 * c * dtheta),
        x: (Y0 - K * sp.Matrix([c, s]))[0],
        y: (Y0 - K * sp.Matrix([c, s]))[1],
        dx: (Y1 - K * dtheta * sp.Matrix([-s, c]))[0],
        dy: (Y1 - K * dtheta * sp.Matrix([-s, c]))[1],
    }
    rho_squared_flat = sp.expand(w.dot(w))                                # (24)
    return Derivation(
        output=h, d1=d1, d2_in_a=d2_in_a, d2_input_matrix=M, feedback=feedback,
        ddtheta=ddtheta, d2=d2, d3=d3, d4=d4, A=A, b=b, rho=rho, control=control,
        rho_squared_flat=rho_squared_flat, inverse=inverse,
    )


def inverse_round_trip(inverse):
    """The residuals of an inverse map of the flat coordinates composed with the derived forward map.

    Each row of ``inverse`` (a dict like :attr:`Derivation.inverse`, e.g. the printed (23)) is
    evaluated on the derived flat coordinates (13), (14), (16), (19) of a state, with the rows
    before it (``theta``, then ``xi``, ...) taken at their round-trip value, the state itself;
    the round trip holds when every residual ``row - state variable`` is exactly 0 (a variable with
    no row has the residual ``variable``).  The row of
    ``theta`` (an angle: ``atan2``) is compared through its cosine and sine, with ``sgn`` the
    sign of rho: ``xi = sgn r - g0 sin(theta)``, ``r > 0``, for ``sgn = +1`` and ``-1``.

    Returns
    -------
    dict
        symbol -> residual; ``theta`` -> Matrix ``(cos, sin)`` residuals for ``sgn = +1, -1``.
    """
    d = derivation()
    out = {theta: sp.Matrix(_theta_round_trip(inverse[theta]))}
    for var, row in inverse.items():
        if var != theta:
            out[var] = _row_round_trip(var, row)
    for var in d.inverse:
        if var not in inverse:       # no row gives this variable back (e.g. one keyed by the wrong symbol)
            out[var] = var
    return out


# The residual of one row depends on that row alone: kept, so that an inverse map that differs from another in
# one row (a mutant of the printed (23), claims.printed_mutation) simplifies only that row again.
@lru_cache(maxsize=None)
def _theta_round_trip(row):
    d = derivation()
    r = sp.Symbol("r", positive=True)
    rows = []
    for sign in (1, -1):
        back = d.on_state(row).subs(sgn, sign).subs(xi, sign * r - g0 * sp.sin(theta))
        rows += [sp.simplify(sp.cos(back) - sp.cos(theta)), sp.simplify(sp.sin(back) - sp.sin(theta))]
    return sp.ImmutableMatrix(rows)


@lru_cache(maxsize=None)
def _row_round_trip(var, row):
    return trig_difference(derivation().on_state(row), var)

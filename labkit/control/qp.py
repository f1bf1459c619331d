"""The quadratic program of eq. (2) and its three backends: DAQP (the loop), OSQP, cvxpy (teaching).

    minimise    |A x + b|^2 + lam |x|^2
    subject to  W x <= w,   lower <= x <= upper

``A``/``b`` stack the task terms (eq. 2 has ``A = J``, ``b = eta x_tilde``). Every
backend solves the same :class:`QP` and returns a :class:`Solution` whose ``status`` is
``"optimal"``, ``"infeasible"`` or ``"failed"``; ``x`` is ``None`` unless optimal.

- :class:`DaqpQP` (the default) calls DAQP, a dual active-set solver for small dense
  QPs: ``H = A^T A + lam I``, the joint box as its simple bounds, a few active-set
  iterations from scratch each step.
- :class:`OsqpQP` calls OSQP directly: a fixed sparsity pattern (dense ``W``, identity
  for the box) set up once, then ``update(Px=, q=, Ax=, l=, u=)`` and a warm-started
  solve with ``eps = 1e-6`` and polishing. Before calling OSQP it checks the
  unconstrained minimiser (optimal when it meets every row) and, when that misses rows
  by under 1e-3 only, one KKT-verified active-set step: there OSQP's polishing finds no
  active set (and OSQP 1.x prints a line per solve, osqp issue #785). If ADMM does not
  converge (max iterations, rare), that QP is handed to the cvxpy backend.
- :class:`CvxpyQP` states the problem once with cvxpy parameters (DPP), so cvxpy
  compiles it on the first solve only; it is solved by Clarabel (interior point).

**Why DAQP.** The QP is tiny and dense (6 variables, 13 rows on the paper's constraint
set, 40 with the JACO's three control points), so a dense active-set method finds the
exact optimum in a few iterations where ADMM (OSQP) needs tens and an interior point
(Clarabel) pays cvxpy's own compilation. Measured on the controller's own QPs (the 300
states of ``labkit bench``'s control loop; median per solve, H, f and the Python call
included; each candidate in its own warm loop, the loops interleaved; deviation from
Clarabel at 1e-10):

=====================================  ==========  ================  =============
candidate                              median us   max |x - cvxpy|   max violation
=====================================  ==========  ================  =============
DAQP 0.11.0, ``daqp.solve``            11.2        9e-08             4e-15
DAQP 0.11.0, ``Model.update + solve``  10.7        9e-08             5e-15
quadprog 0.1.14                        19.4        9e-08             1e-16
ProxSuite 0.8.0, dense, ``update``     110         3e-05             4e-10
OSQP 1.1.3 (:class:`OsqpQP`)           45.3        9e-08             1e-16
cvxpy / Clarabel (:class:`CvxpyQP`)    1252        --                0
=====================================  ==========  ================  =============

On 300 random states (some infeasible) and with the three control points (40 and 48
rows) the order stays: DAQP 12-14 us, quadprog 20-23, OSQP 76-164, ProxSuite 138-253,
Clarabel 1.2-1.6 ms; all but ProxSuite agree with Clarabel to 1e-7 and on which QPs
are infeasible. DAQP is the fastest and as exact as quadprog; it is MIT-licensed plain C
with no dependency, maintained (0.11.0 is of 2026) and regularises a singular ``H``
itself (``lam = 0``). quadprog is twice as slow, GPL-licensed and needs a strictly
positive definite ``H``; ProxSuite (through its ``cmeel`` packaging) is ten times slower
and looser at the same tolerance. :class:`DaqpQP` calls ``daqp.solve``: DAQP's ``Model``
reuses its workspace but, with ``H`` and ``W`` new every step, saves under 1 us.

"""
from __future__ import annotations

import time
from dataclasses import dataclass
from math import isfinite

import numpy as np
from scipy.linalg.lapack import dposv

from labkit.errors import ControlError

#: A returned x may violate a row by at most this much (rad/s units of the row) to count as optimal.
FEASIBILITY_TOL = 1e-5

#: The OSQP backend returns the unconstrained minimiser when it violates no row by more than this,
#: and tries one active-set step (:func:`active_set_step`) when it violates rows by at most NEAR_TOL.
SHORTCUT_TOL, NEAR_TOL = 1e-6, 1e-3


class InfeasibleQP(ControlError, ValueError):
    """Eq. (2) has no solution (infeasible rows) or the solver could not find one."""


@dataclass(eq=False, slots=True)
class QP:
    """Data of eq. (2): task ``A`` (k, n), ``b`` (k,), damping ``lam``, rows ``W`` (m, n),
    ``w`` (m,), bounds ``lower``/``upper`` (n,). (Not frozen: one is built every control step,
    and a frozen dataclass costs more to build than the rest of the step's bookkeeping.)"""

    A: np.ndarray
    b: np.ndarray
    lam: float
    W: np.ndarray
    w: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def violation(self, x) -> float:
        """Largest violation of any row or bound by ``x`` (0 when feasible)."""
        worst = max((self.lower - x).max(), (x - self.upper).max(), 0.0)
        return float(max((self.W @ x - self.w).max(), worst) if len(self.w) else worst)

    def objective(self, x) -> float:
        """The cost ``|A x + b|^2 + lam |x|^2``."""
        r = self.A @ x + self.b
        return float(r @ r + self.lam * x @ x)

    def soften(self, k: int, rho: float, s_max: float = 10.0) -> "QP":
        """The least-violating form: the first ``k`` rows get slacks ``0 <= s <= s_max``.

        Variables ``[x; s]``; rows ``W_i x - s_i <= w_i`` for ``i < k``; the cost gains
        ``rho |s|^2``. Always feasible when the other rows and the bounds are.
        """
        (t, n), m = self.A.shape, len(self.w)
        A = np.zeros((t + k, n + k))
        A[:t, :n], A[t:, n:] = self.A, np.sqrt(rho) * np.eye(k)
        W = np.zeros((m, n + k))
        W[:, :n], W[:k, n:] = self.W, -np.eye(k)
        return QP(A, np.concatenate([self.b, np.zeros(k)]), self.lam, W, self.w,
                  np.concatenate([self.lower, np.zeros(k)]), np.concatenate([self.upper, np.full(k, s_max)]))


@dataclass(eq=False, slots=True)
class Solution:
    """A backend's answer: ``x`` (None unless optimal), ``status``, solver ``detail``, wall ``seconds``
    (not frozen, as :class:`QP`: one is built every control step)."""

    x: np.ndarray | None
    status: str
    detail: str
    seconds: float


def _accept(qp: QP, x, detail: str, t0: float) -> Solution:
    """Optimal if ``x`` is finite and feasible to :data:`FEASIBILITY_TOL`; clipped into the box."""
    if x is None:
        return Solution(None, "failed", f"{detail}: no solution", time.perf_counter() - t0)
    x = np.minimum(np.maximum(x, qp.lower), qp.upper)  # NaN stays NaN
    # the box holds after clipping; a NaN anywhere makes `worst` NaN (or the sum NaN when m = 0)
    worst = (qp.W @ x - qp.w).max() if len(qp.w) else 0.0 * x.sum()
    if not worst <= FEASIBILITY_TOL:
        reason = f"rows violated by {worst:.2e}" if np.isfinite(worst) else "no finite solution"
        return Solution(None, "failed", f"{detail}: {reason}", time.perf_counter() - t0)
    return Solution(x, "optimal", detail, time.perf_counter() - t0)


def active_set_step(H, f, qp: QP, x):
    """One active-set step of eq. (2) from its unconstrained minimiser ``x``; None if not optimal.

    The rows (and bounds) ``x`` violates are made equalities: ``x* = x - H^-1 G_a^T mu`` with
    ``(G_a H^-1 G_a^T) mu = G_a x - h_a``. The result is returned only if it passes the KKT
    test of a convex QP (``mu >= 0``, every other row and bound met), so it is *the* optimum.
    """
    G = np.vstack([qp.W, np.eye(len(x)), -np.eye(len(x))])
    h = np.concatenate([qp.w, qp.upper, -qp.lower])
    act = G @ x - h > SHORTCUT_TOL
    Ga = G[act]
    if not 0 < len(Ga) <= len(x):
        return None
    HiG = np.linalg.solve(H, Ga.T)
    try:
        mu = np.linalg.solve(Ga @ HiG, Ga @ x - h[act])
    except np.linalg.LinAlgError:
        return None
    x = x - HiG @ mu
    if (mu < 0).any() or (G @ x - h).max() > SHORTCUT_TOL:
        return None
    return np.minimum(np.maximum(x, qp.lower), qp.upper)


class CvxpyQP:
    """Eq. (2) in cvxpy with parameters, compiled once per shape (n, k, m)."""

    name = "cvxpy"

    def __init__(self, n: int, k: int, m: int, solver: str = "CLARABEL", **options):
        import cvxpy as cp

        self._cp, self.shape, self.solver = cp, (n, k, m), solver
        # Clarabel's default gap tolerance (1e-8) leaves q_dot uncertain by ~1e-4 along the
        # flat directions of the cost (curvature lam = 0.01); 1e-10 pins it to ~1e-6.
        self.options = dict(tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10) if solver == "CLARABEL" else {}
        self.options.update(options)
        self.x = cp.Variable(n, name="qdot")
        self.A, self.b = cp.Parameter((k, n), name="A"), cp.Parameter(k, name="b")
        self.lam = cp.Parameter(nonneg=True, name="lam")
        self.lower, self.upper = cp.Parameter(n, name="lower"), cp.Parameter(n, name="upper")
        cost = cp.sum_squares(self.A @ self.x + self.b) + self.lam * cp.sum_squares(self.x)
        constraints = [self.x >= self.lower, self.x <= self.upper]
        if m:
            self.W, self.w = cp.Parameter((m, n), name="W"), cp.Parameter(m, name="w")
            constraints.append(self.W @ self.x <= self.w)
        self.problem = cp.Problem(cp.Minimize(cost), constraints)
        assert self.problem.is_dpp()

    def solve(self, qp: QP) -> Solution:
        """Set the parameters and solve; statuses mapped to optimal / infeasible / failed."""
        cp, t0 = self._cp, time.perf_counter()
        try:
            self.A.value, self.b.value, self.lam.value = qp.A, qp.b, qp.lam
            self.lower.value, self.upper.value = qp.lower, qp.upper
            if self.shape[2]:
                self.W.value, self.w.value = qp.W, qp.w
            retried = self._solve()
        except (cp.SolverError, ValueError) as exc:  # ValueError: NaN/inf data
            return Solution(None, "failed", f"cvxpy: {exc}", time.perf_counter() - t0)
        status = self.problem.status
        detail = f"cvxpy/{self.solver}: {status}" + (" at the solver's default tolerances" if retried else "")
        if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            return Solution(None, "infeasible", detail, time.perf_counter() - t0)
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return Solution(None, "failed", detail, time.perf_counter() - t0)
        return _accept(qp, self.x.value, detail, t0)

    def _solve(self) -> bool:
        """Solve at this backend's tolerances; if Clarabel gives up there (it does on a few of the
        controller's QPs at 1e-10), once more at its default 1e-8 (given explicitly: cvxpy keeps
        a warm solver's previous settings). True when retried."""
        try:
            self.problem.solve(solver=self.solver, **self.options)
            return False
        except self._cp.SolverError:
            if self.solver != "CLARABEL":
                raise
        self.problem.solve(solver=self.solver, **dict(self.options, tol_gap_abs=1e-8, tol_gap_rel=1e-8, tol_feas=1e-8))
        return True


class OsqpQP:
    """Eq. (2) on OSQP directly: fixed sparsity, in-place updates, warm start, polishing."""

    name = "osqp"

    def __init__(self, n: int, k: int, m: int, eps: float = 1e-6, max_iter: int = 4000):
        import osqp
        import scipy.sparse as sp

        self._osqp, self.shape = osqp, (n, k, m)
        # P: upper triangle of the dense n x n Hessian, column by column (CSC order).
        self._triu = tuple(np.array(ix) for ix in zip(*[(i, j) for j in range(n) for i in range(j + 1)]))
        P = sp.csc_matrix((np.ones(len(self._triu[0])), (self._triu[0], self._triu[1])), shape=(n, n))
        # A = [W; I]: column j holds W[:, j] (rows 0..m-1) then the box row m + j.
        rows = np.concatenate([np.r_[np.arange(m), m + j] for j in range(n)])
        indptr = np.arange(0, (m + 1) * n + 1, m + 1)
        A = sp.csc_matrix((np.ones(len(rows)), rows, indptr), shape=(m + n, n))
        self._ax = np.ones((n, m + 1))  # Ax in CSC order: row j = column j of A
        self._l = np.full(m + n, -osqp.constant("OSQP_INFTY"))
        self._u = np.zeros(m + n)
        self.solver = osqp.OSQP()
        self.solver.setup(P, np.zeros(n), A, self._l, np.ones(m + n), verbose=False,
                          eps_abs=eps, eps_rel=eps, polishing=True, warm_starting=True,
                          max_iter=max_iter)
        self._ext = self.solver._solver
        self._fallback = None
        self._solved = int(osqp.SolverStatus.OSQP_SOLVED)
        self._infeasible = {int(osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE),
                            int(osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE_INACCURATE)}

    def solve(self, qp: QP) -> Solution:
        """Update P, q, A, l, u in place and solve from the previous solution."""
        t0 = time.perf_counter()
        H = qp.A.T @ qp.A
        H.flat[:: len(H) + 1] += qp.lam  # + lam I
        f = qp.A.T @ qp.b
        if qp.lam > 0:
            # If the unconstrained minimiser -H^-1 f meets every row (to SHORTCUT_TOL) it is
            # the optimum (KKT with zero multipliers): no OSQP call.
            _, x, info = dposv(H, -f)  # Cholesky solve, far less overhead than np.linalg.solve
            worst = qp.violation(x) if info == 0 else np.inf
            if worst <= SHORTCUT_TOL:
                x = np.minimum(np.maximum(x, qp.lower), qp.upper)
                return Solution(x, "optimal", "unconstrained minimiser feasible", time.perf_counter() - t0)
            if worst <= NEAR_TOL:  # barely violated rows: ADMM cannot see them active either
                x = active_set_step(H, f, qp, x)
                if x is not None:
                    return Solution(x, "optimal", "one active-set step (KKT verified)", time.perf_counter() - t0)
        m = self.shape[2]
        self._ax[:, :m] = qp.W.T
        self._l[m:], self._u[:m], self._u[m:] = qp.lower, qp.w, qp.upper
        # The compiled solver object under osqp.OSQP (osqp 1.x): its Python wrapper's
        # update()/solve() copy every info field and clip l/u on each call, which costs
        # more than the solve itself here. l/u are already finite (+-OSQP_INFTY).
        ext = self._ext
        ext.update_data_vec(q=f, l=self._l, u=self._u)
        ext.update_data_mat(P_x=H[self._triu], P_i=None, A_x=self._ax.ravel(), A_i=None)
        ext.solve()
        info = ext.info
        status = int(info.status_val)
        detail = f"osqp: {info.status} ({info.iter} iterations)"
        if status in self._infeasible:
            return Solution(None, "infeasible", detail, time.perf_counter() - t0)
        if status != self._solved:
            # Rare (a few in 1000 random states): ADMM stalls near 1e-6 on a degenerate
            # problem. Solve this one QP with the interior-point backend instead.
            if self._fallback is None:
                self._fallback = CvxpyQP(*self.shape)
            sol = self._fallback.solve(qp)
            return Solution(sol.x, sol.status, f"{detail}; fallback {sol.detail}", time.perf_counter() - t0)
        return _accept(qp, np.array(ext.solution.x), detail, t0)


class DaqpQP:
    """Eq. (2) on DAQP, a dual active-set solver for small dense QPs (the default backend).

    ``H = A^T A + lam I`` and ``f = A^T b`` (the cost up to a constant, halved), the
    joint box as DAQP's simple bounds and ``W x <= w`` as its rows, solved from scratch
    every step (each solve takes a few active-set iterations; DAQP's own time is under
    1 us, the rest is the Python call). Primal tolerance 1e-9, so that no row is violated
    by more than that. DAQP exit flags: 1 optimal; -1 infeasible; any other flag
    (cycling, iteration limit) hands that one QP to the cvxpy backend, as OSQP's stalls
    do. A NaN in the data is reported as ``"failed"`` by :func:`_accept`.
    """

    name = "daqp"

    def __init__(self, n: int, k: int, m: int, primal_tol: float = 1e-9, iter_limit: int = 1000):
        import daqp

        self._daqp, self.shape = daqp.solve, (n, k, m)
        self._settings = dict(primal_tol=primal_tol, iter_limit=iter_limit)
        self._upper = np.empty(n + m)  # [upper; w]: the first n entries are DAQP's simple bounds
        self._lower = np.full(n + m, -1e30)  # [lower; -inf] (DAQP's infinity is 1e30)
        self._sense = np.zeros(n + m, dtype=np.int32)
        self._lam, self._lam_eye = 0.0, np.zeros((n, n))
        self._fallback = None

    def solve(self, qp: QP) -> Solution:
        """Build H and f, fill the bound vectors and solve."""
        t0 = time.perf_counter()
        n, A = self.shape[0], qp.A
        if qp.lam != self._lam:
            self._lam, self._lam_eye = qp.lam, qp.lam * np.eye(n)
        At = A.T
        H = np.dot(At, A)   # np.dot: the same products as @, sooner on arrays this small
        H += self._lam_eye
        upper, lower = self._upper, self._lower
        upper[:n], upper[n:], lower[:n] = qp.upper, qp.w, qp.lower
        x, _, flag, info = self._daqp(H, np.dot(At, qp.b), qp.W, upper, lower, self._sense, **self._settings)
        if flag == 1:  # DAQP stops only at a point feasible to primal_tol: clip into the box, check finite
            np.minimum(np.maximum(x, qp.lower, out=x), qp.upper, out=x)
            if isfinite(sum(x.tolist())):
                return Solution(x, "optimal", "daqp: optimal", time.perf_counter() - t0)
            return Solution(None, "failed", "daqp: no finite solution", time.perf_counter() - t0)
        detail = f"daqp: exit flag {flag} ({info['iterations']} iterations)"
        if flag == -1:
            return Solution(None, "infeasible", f"{detail}, infeasible", time.perf_counter() - t0)
        if self._fallback is None:
            self._fallback = CvxpyQP(*self.shape)
        sol = self._fallback.solve(qp)
        return Solution(sol.x, sol.status, f"{detail}; fallback {sol.detail}", time.perf_counter() - t0)


BACKENDS = {"daqp": DaqpQP, "osqp": OsqpQP, "cvxpy": CvxpyQP}


def make_backend(name: str, n: int, k: int, m: int):
    """A backend instance for ``n`` variables, ``k`` task rows and ``m`` VFI rows."""
    if name not in BACKENDS:
        raise ControlError(f"unknown QP backend {name!r}; choose one of {', '.join(BACKENDS)}")
    return BACKENDS[name](n, k, m)


def solve_eq2(J, x_tilde, W, w, eta, lam, lower=None, upper=None):
    """Eq. (2) once, in cvxpy: ``argmin |J q_dot + eta x_tilde|^2 + lam |q_dot|^2`` s.t. ``W q_dot <= w``.

    Plain arrays in (``J`` (k, n) or (n,), ``x_tilde`` (k,) or float, ``W`` (m, n), ``w``
    (m,), optional bounds (n,)); returns ``q_dot`` (n,). Raises :class:`InfeasibleQP` (a
    :class:`ControlError` and a ``ValueError``) if the problem is infeasible or the solver fails.

    >>> solve_eq2([[1.0, 0.0]], [0.5], [[1.0, 0.0]], [-0.6], eta=1.0, lam=0.01).round(4) + 0.0
    array([-0.6,  0. ])
    """
    J = np.atleast_2d(np.asarray(J, dtype=float))
    n = J.shape[1]
    W = np.asarray(W, dtype=float).reshape(-1, n)
    big = np.full(n, 1e6)
    qp = QP(J, eta * np.atleast_1d(np.asarray(x_tilde, dtype=float)), float(lam), W,
            np.asarray(w, dtype=float).reshape(-1),
            -big if lower is None else np.asarray(lower, dtype=float),
            big if upper is None else np.asarray(upper, dtype=float))
    sol = CvxpyQP(n, J.shape[0], W.shape[0]).solve(qp)
    if sol.status != "optimal":
        raise InfeasibleQP(f"eq. (2) has no solution: {sol.status} ({sol.detail})")
    return sol.x

"""Geometrically exact planar co-rotational beam in a spinning frame (independent reference).

Purpose
-------
An independent, full-order, geometrically nonlinear answer for a cantilever spun
up in its own plane (paper Fig. 6; Kane, Ryan & Banerjee 1987).  Nothing here uses
vibration modes, motion-stiffness matrices, or any module of ``dynamics`` or
``preprocess``: it is a nodal finite-element model with large element rotations and
axial stretch, integrated implicitly in time on the full nodal system.

Kinematics (rotating frame)
---------------------------
The base frame B rotates about ``b3`` with the prescribed rate ``ω(t)`` (and
``ω̇(t)``); its origin O is fixed in N.  The beam lies along ``b1`` from O
(clamped) to ``x = L`` and bends in the ``b1``–``b2`` plane (the spin plane),
where the in-plane bending is softened by the centrifugal field and stiffened by
the centrifugal tension.  Node ``i`` has reference position ``X_i = (x_i, 0)``
and three DOFs in B: displacements ``u_i`` (along ``b1``), ``w_i`` (along ``b2``)
and the cross-section rotation ``θ_i`` relative to B (about ``b3``).  The
position of node ``i`` in B is ``p_i = X_i + (u_i, w_i)``.

The inertial acceleration of a point at ``p`` (B components, ``J = [[0, −1],
[1, 0]]`` so that ``b3 × p = J p``) is

    a = p̈ + 2 ω J ṗ + ω̇ J p − ω² p .

Mass is lumped at the nodes (``ρA ℓ`` at interior nodes, ``ρA ℓ/2`` at the ends;
rotatory inertia of the cross-section neglected, as in the paper's Fig. 6 run),
so the translational equations are Newton's law for point masses ``m_i``:

    m_i (p̈_i + 2 ω J ṗ_i + ω̇ J p_i − ω² p_i) + f_int,i(d) = 0 ,

and the rotational DOFs are massless: ``f_int,θ(d) = 0``.  In matrix form, with
``d`` the free nodal DOFs,

    M d̈ + G(t) ḋ + H(t) d + f_int(d) + F(t) = 0 ,
    G = 2 ω M_J,  H = M (ω̇ J − ω² I),  F = M (ω̇ J − ω² I) X ,

where ``M`` is the diagonal lumped mass (zero on ``θ``) and ``M_J`` places
``m_i J`` on the ``(u_i, w_i)`` block.  ``−ω² M d`` is the centrifugal softening,
``−M ω̇ J X`` the Euler (spin-up) load, ``ω² M X`` the centrifugal load whose
tension stiffens the beam through ``f_int``.  All of it is exact: no small-motion
assumption enters the kinematics.

Co-rotational Euler–Bernoulli element (Crisfield 1991, Vol. 1, Ch. 7)
--------------------------------------------------------------------
Element ``e`` from node 1 to node 2 (initial length ``ℓ0``, initially along
``b1``).  The current chord ``Δ = p2 − p1`` has length ``ℓ`` and angle ``β``
(``c = cos β``, ``s = sin β``).  Rigid motion is removed exactly; what is left is
measured in the rotated chord frame:

    ū = ℓ − ℓ0 = (2 ℓ0 Δu + Δu² + Δw²)/(ℓ + ℓ0)   (no cancellation),
    θ̄1 = θ1 − β,   θ̄2 = θ2 − β ,

and the local, linear Euler–Bernoulli element gives the axial force and end
moments ``N = EA ū/ℓ0``, ``M1 = (EI/ℓ0)(4θ̄1 + 2θ̄2)``, ``M2 = (EI/ℓ0)(2θ̄1 +
4θ̄2)``.  With ``r = [−c, −s, 0, c, s, 0]`` and ``z = [s, −c, 0, −s, c, 0]``,
``δℓ = r·δp`` and ``δβ = z·δp/ℓ``; the element internal force (from the strain
energy ``½ N ū + ½ (M1 θ̄1 + M2 θ̄2)``, hence conservative) is

    f_e = N r + M1 (e3 − z/ℓ) + M2 (e6 − z/ℓ)

and its exact tangent

    K_e = Bᵀ D B + (N/ℓ) z zᵀ + ((M1 + M2)/ℓ²)(r zᵀ + z rᵀ),

``B = [r; e3 − z/ℓ; e6 − z/ℓ]``, ``D = diag(EA/ℓ0, (EI/ℓ0)[[4, 2], [2, 4]])``.
Large element rotations and the coupling of stretch and bending (the source of
the centrifugal stiffening) are therefore represented exactly; only the local
deformation within each element is linear, which converges as ``ℓ0 → 0``.

Time integration
----------------
Hilber–Hughes–Taylor α-method (HHT, 1977) on the full nodal system, with Newton
iterations on ``d_{n+1}`` and the exact tangent:

    M a_{n+1} + (1 + α) Q_{n+1} − α Q_n = 0,  Q = G v + H d + f_int(d) + F ,
    d_{n+1} = d_n + h v_n + h² ((½ − β) a_n + β a_{n+1}),
    v_{n+1} = v_n + h ((1 − γ) a_n + γ a_{n+1}),
    γ = ½ − α,  β = ¼ (1 − α)²,  −⅓ ≤ α ≤ 0 .

It is second-order accurate and damps the stiff axial and high bending modes
(``α < 0``).  The massless rotational rows read ``(1 + α) f_θ(d_{n+1}) = α
f_θ(d_n)``, so they hold exactly at every step when they hold at the start.
(This is deliberately a different scheme from the Chung–Hulbert generalized-α of
``dynamics``.)

The spin-up law (paper Eq. 1) is re-implemented here (:func:`spin_up`) so that
no code is shared with the engine under test.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_banded
from scipy.optimize import brentq

__all__ = [
    "PlanarBeam",
    "PlanarBeamResult",
    "spin_up",
    "simulate_spin",
    "steady_spin_state",
    "small_vibration_frequencies",
    "euler_bernoulli_roots",
]

_DOFS = 3  # u, w, θ per node

RateFunction = Callable[[float], tuple[float, float]]


# ------------------------------------------------------------------ model
@dataclass(frozen=True)
class PlanarBeam:
    """A uniform straight cantilever along ``b1`` from O, clamped at O.

    Parameters
    ----------
    length : float
        L [m].
    n_elements : int
        Number of equal co-rotational elements (≥ 1).
    axial_stiffness : float
        EA [N].
    bending_stiffness : float
        EI about ``b3`` (in-plane bending) [N m²].
    mass_per_length : float
        ρA [kg/m].
    """

    length: float
    n_elements: int
    axial_stiffness: float
    bending_stiffness: float
    mass_per_length: float
    element_length: float = field(init=False)
    nodal_mass: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.n_elements < 1:
            raise ValueError(f"n_elements must be ≥ 1, got {self.n_elements}")
        for name in ("length", "axial_stiffness", "bending_stiffness", "mass_per_length"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")
        le = self.length / self.n_elements
        masses = np.full(self.n_elements + 1, self.mass_per_length * le)
        masses[[0, -1]] *= 0.5
        object.__setattr__(self, "element_length", le)
        object.__setattr__(self, "nodal_mass", masses)

    @classmethod
    def tube(
        cls,
        length: float,
        n_elements: int,
        *,
        outer_diameter: float,
        wall: float,
        youngs_modulus: float,
        density: float,
    ) -> PlanarBeam:
        """A thin-walled circular tube (the paper's Fig. 6 antenna boom)."""
        inner = outer_diameter - 2.0 * wall
        area = math.pi / 4.0 * (outer_diameter**2 - inner**2)
        inertia = math.pi / 64.0 * (outer_diameter**4 - inner**4)
        return cls(
            length, n_elements, youngs_modulus * area, youngs_modulus * inertia, density * area
        )

    # -------------------------------------------------------- bookkeeping
    @property
    def n_nodes(self) -> int:
        """Number of nodes, the clamped one included."""
        return self.n_elements + 1

    @property
    def n_free(self) -> int:
        """Number of free DOFs (3 per node, the clamp's removed)."""
        return _DOFS * self.n_elements

    @property
    def reference_positions(self) -> np.ndarray:
        """``(n_nodes, 2)`` undeformed node positions ``X_i`` in B [m]."""
        x = np.linspace(0.0, self.length, self.n_nodes)
        return np.column_stack([x, np.zeros_like(x)])

    @property
    def first_frequency(self) -> float:
        """Euler–Bernoulli first cantilever frequency ``1.8751² √(EI/(ρA L⁴))`` [rad/s]."""
        return euler_bernoulli_roots(1)[0] ** 2 * math.sqrt(
            self.bending_stiffness / (self.mass_per_length * self.length**4)
        )

    def mass_diagonal(self) -> np.ndarray:
        """Lumped mass on the free DOFs ``(n_free,)``: ``m_i`` on u, w; 0 on θ."""
        m = np.zeros((self.n_nodes, _DOFS))
        m[:, 0] = m[:, 1] = self.nodal_mass
        return m[1:].reshape(-1)

    def spin_coupling(self) -> np.ndarray:
        """``M_J`` on the free DOFs: ``m_i J`` on each ``(u_i, w_i)`` block.

        ``J = [[0, −1], [1, 0]]``, so that ``M_J p`` is ``m_i b3 × p_i``.
        """
        mj = np.zeros((self.n_free, self.n_free))
        masses = self.nodal_mass[1:]
        iu = _DOFS * np.arange(self.n_elements)
        mj[iu, iu + 1] = -masses
        mj[iu + 1, iu] = masses
        return mj

    # -------------------------------------------------------- elasticity
    def internal_force(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Co-rotational internal force and its tangent on the free DOFs.

        Parameters
        ----------
        d : (n_free,)
            Free nodal DOFs ``(u_i, w_i, θ_i)`` for nodes 1..n.

        Returns
        -------
        force : (n_free,)
        tangent : (n_free, n_free)
        """
        full = np.concatenate([np.zeros(_DOFS), np.asarray(d, dtype=float)])
        pe = np.stack([full[0:-_DOFS].reshape(-1, _DOFS), full[_DOFS:].reshape(-1, _DOFS)], axis=1)
        pe = pe.reshape(self.n_elements, 2 * _DOFS)  # (u1, w1, θ1, u2, w2, θ2) per element
        l0 = self.element_length
        du = pe[:, 3] - pe[:, 0]
        dw = pe[:, 4] - pe[:, 1]
        dx = l0 + du
        chord = np.hypot(dx, dw)
        stretch = (2.0 * l0 * du + du**2 + dw**2) / (chord + l0)
        c, s = dx / chord, dw / chord
        beta = np.arctan2(dw, dx)
        th1 = pe[:, 2] - beta
        th2 = pe[:, 5] - beta
        ea, ei = self.axial_stiffness, self.bending_stiffness
        axial = ea * stretch / l0
        m1 = ei / l0 * (4.0 * th1 + 2.0 * th2)
        m2 = ei / l0 * (2.0 * th1 + 4.0 * th2)

        zero = np.zeros_like(c)
        r = np.stack([-c, -s, zero, c, s, zero], axis=1)
        z = np.stack([s, -c, zero, -s, c, zero], axis=1)
        b1 = -z / chord[:, None]
        b1[:, 2] += 1.0
        b2 = -z / chord[:, None]
        b2[:, 5] += 1.0
        fe = axial[:, None] * r + m1[:, None] * b1 + m2[:, None] * b2

        def outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            return a[:, :, None] * b[:, None, :]

        ke = (
            (ea / l0) * outer(r, r)
            + (ei / l0)
            * (4 * outer(b1, b1) + 2 * outer(b1, b2) + 2 * outer(b2, b1) + 4 * outer(b2, b2))
            + (axial / chord)[:, None, None] * outer(z, z)
            + ((m1 + m2) / chord**2)[:, None, None] * (outer(r, z) + outer(z, r))
        )
        n_full = _DOFS * self.n_nodes
        dofs = _DOFS * np.arange(self.n_elements)[:, None] + np.arange(2 * _DOFS)[None, :]
        flat = (dofs[:, :, None] * n_full + dofs[:, None, :]).reshape(-1)
        force = np.bincount(dofs.reshape(-1), fe.reshape(-1), minlength=n_full)
        tangent = np.bincount(flat, ke.reshape(-1), minlength=n_full * n_full)
        tangent = tangent.reshape(n_full, n_full)
        return force[_DOFS:], tangent[_DOFS:, _DOFS:]


# ------------------------------------------------------------- motion
def spin_up(t: float, final_rate: float, rise_time: float) -> tuple[float, float]:
    """Paper Eq. 1 (own implementation): ``(ω, ω̇)`` at time ``t``.

    ``ω = (Ω/T)(t − (T/2π) sin(2πt/T))``, ``ω̇ = (Ω/T)(1 − cos(2πt/T))`` for
    ``0 ≤ t < T``; ``(Ω, 0)`` after, ``(0, 0)`` before.
    """
    if t <= 0.0:
        return 0.0, 0.0
    if t >= rise_time:
        return final_rate, 0.0
    phase = 2.0 * math.pi * t / rise_time
    return (
        final_rate / rise_time * (t - rise_time / (2.0 * math.pi) * math.sin(phase)),
        final_rate / rise_time * (1.0 - math.cos(phase)),
    )


# ------------------------------------------------------------- results
@dataclass(frozen=True)
class PlanarBeamResult:
    """Time history of :func:`simulate_spin`.

    Attributes
    ----------
    t : (nt,)
        Output times [s].
    d : (nt, n_free)
        Free nodal DOFs ``(u_i, w_i, θ_i)`` for nodes 1..n, in B.
    info : dict
        ``n_steps``, ``dt``, ``alpha``, ``newton_iterations`` (total),
        ``max_newton_iterations`` (in one step), ``wall_time_s``.
    """

    t: np.ndarray
    d: np.ndarray
    info: dict

    @property
    def tip_transverse(self) -> np.ndarray:
        """In-plane deflection of the tip along ``b2`` (relative to the rotating base line) [m]."""
        return self.d[:, -2]

    @property
    def tip_axial(self) -> np.ndarray:
        """Displacement of the tip along ``b1`` (stretch minus foreshortening) [m]."""
        return self.d[:, -3]


# --------------------------------------------------------- integration
def _spin_terms(
    rate: float, rate_dot: float, mj: np.ndarray, mdiag: np.ndarray, x_ref: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``G``, ``H`` and ``F`` of the rotating-frame equation at one instant."""
    g = 2.0 * rate * mj
    h = rate_dot * mj - rate**2 * np.diag(mdiag)
    return g, h, h @ x_ref


def _reference_vector(beam: PlanarBeam) -> np.ndarray:
    """``X`` on the free DOFs: ``x_i`` on ``u_i``, 0 on ``w_i`` and ``θ_i``."""
    x_ref = np.zeros((beam.n_elements, _DOFS))
    x_ref[:, 0] = beam.reference_positions[1:, 0]
    return x_ref.reshape(-1)


#: Half-bandwidth of every matrix of the free system (node-major DOFs, 2-node elements).
_HALF_BAND = 2 * _DOFS - 1


def _banded_solve(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve with the band ``|i − j| ≤ 5`` only (exact: nothing lies outside it)."""
    n = matrix.shape[0]
    bands = np.zeros((2 * _HALF_BAND + 1, n))
    for offset in range(-_HALF_BAND, _HALF_BAND + 1):
        diagonal = np.diagonal(matrix, offset)
        if offset >= 0:
            bands[_HALF_BAND - offset, offset:] = diagonal
        else:
            bands[_HALF_BAND - offset, : n + offset] = diagonal
    return solve_banded((_HALF_BAND, _HALF_BAND), bands, rhs)


def simulate_spin(
    beam: PlanarBeam,
    rate: RateFunction,
    t_end: float,
    dt: float,
    *,
    alpha: float = -0.05,
    output_interval: float | None = None,
    tolerance: float = 1e-10,
    max_iterations: int = 25,
) -> PlanarBeamResult:
    """Response of the beam to a prescribed spin ``ω(t)`` about ``b3``, from rest.

    Parameters
    ----------
    beam : PlanarBeam
    rate : callable ``t -> (ω, ω̇)``
        Spin rate of B and its derivative [rad/s, rad/s²] (e.g. ``lambda t:
        spin_up(t, 0.06, 1200.0)``); the beam starts undeformed at rest in B,
        which must be an equilibrium (``ω(0) = ω̇(0) = 0``).
    t_end : float
        End time [s].
    dt : float
        Fixed step [s]; ``t_end/dt`` is rounded to a whole number of steps.
    alpha : float
        HHT parameter, ``−1/3 ≤ α ≤ 0`` (0: trapezoidal rule, no damping).
    output_interval : float, optional
        Spacing of the stored samples [s], rounded to a multiple of the step
        (default: every step).
    tolerance : float
        Newton stops when the largest DOF increment is below ``tolerance · L``.
    max_iterations : int
        Newton iterations allowed per step.

    Returns
    -------
    PlanarBeamResult

    Raises
    ------
    ValueError
        For invalid input, or a non-zero initial spin.
    RuntimeError
        If Newton's method does not converge in a step.
    """
    if not -1.0 / 3.0 <= alpha <= 0.0:
        raise ValueError(f"HHT alpha must lie in [-1/3, 0], got {alpha}")
    if not (t_end > 0 and dt > 0):
        raise ValueError("t_end and dt must be positive")
    if any(abs(v) > 0 for v in rate(0.0)):
        raise ValueError("the spin must start from rest: rate(0) must be (0, 0)")
    n_steps = max(1, int(round(t_end / dt)))
    h = t_end / n_steps
    stride = 1 if output_interval is None else max(1, int(round(output_interval / h)))
    gamma, beta = 0.5 - alpha, 0.25 * (1.0 - alpha) ** 2

    mdiag = beam.mass_diagonal()
    mass = np.diag(mdiag)
    mj = beam.spin_coupling()
    x_ref = _reference_vector(beam)
    n = beam.n_free
    d, v, a = np.zeros(n), np.zeros(n), np.zeros(n)
    f_int, _ = beam.internal_force(d)
    g, hh, f = _spin_terms(*rate(0.0), mj, mdiag, x_ref)
    q_old = g @ v + hh @ d + f_int + f

    times, samples = [0.0], [d.copy()]
    total_iterations, worst = 0, 0
    limit = tolerance * beam.length
    start = time.perf_counter()
    for step in range(1, n_steps + 1):
        t_new = step * h
        g, hh, f = _spin_terms(*rate(t_new), mj, mdiag, x_ref)
        d_pred = d + h * v + h**2 * (0.5 - beta) * a
        v_pred = v + h * (1.0 - gamma) * a
        d_new = d_pred + beta * h**2 * a  # start from constant acceleration
        iteration = 0
        while True:
            iteration += 1
            if iteration > max_iterations:
                raise RuntimeError(f"Newton did not converge at t = {t_new:g} s")
            a_new = (d_new - d_pred) / (beta * h**2)
            v_new = v_pred + gamma * h * a_new
            f_int, k_t = beam.internal_force(d_new)
            q_new = g @ v_new + hh @ d_new + f_int + f
            residual = mdiag * a_new + (1.0 + alpha) * q_new - alpha * q_old
            jacobian = mass / (beta * h**2) + (1.0 + alpha) * (g * (gamma / (beta * h)) + hh + k_t)
            increment = _banded_solve(jacobian, -residual)
            d_new = d_new + increment
            if np.max(np.abs(increment)) < limit:
                break
        a_new = (d_new - d_pred) / (beta * h**2)
        v_new = v_pred + gamma * h * a_new
        f_int, _ = beam.internal_force(d_new)
        q_old = g @ v_new + hh @ d_new + f_int + f
        d, v, a = d_new, v_new, a_new
        total_iterations += iteration
        worst = max(worst, iteration)
        if step % stride == 0 or step == n_steps:
            times.append(t_new)
            samples.append(d.copy())
    info = {
        "n_steps": n_steps,
        "dt": h,
        "alpha": alpha,
        "newton_iterations": total_iterations,
        "max_newton_iterations": worst,
        "wall_time_s": time.perf_counter() - start,
    }
    return PlanarBeamResult(np.asarray(times), np.asarray(samples), info)


# ------------------------------------------------------- linearization
def steady_spin_state(beam: PlanarBeam, spin_rate: float, tolerance: float = 1e-12) -> np.ndarray:
    """Relative equilibrium at constant spin ``Ω``: ``f_int(d) = Ω² M (X + d)``.

    Returns
    -------
    d : (n_free,)
        The centrifugally stretched straight configuration (zero at ``Ω = 0``).
    """
    mdiag = beam.mass_diagonal()
    _, hh, f = _spin_terms(spin_rate, 0.0, beam.spin_coupling(), mdiag, _reference_vector(beam))
    d = np.zeros(beam.n_free)
    for _ in range(50):
        f_int, k_t = beam.internal_force(d)
        increment = np.linalg.solve(k_t + hh, -(f_int + hh @ d + f))
        d += increment
        if np.max(np.abs(increment)) < tolerance * beam.length:
            return d
    raise RuntimeError("steady-spin equilibrium did not converge")


def small_vibration_frequencies(beam: PlanarBeam, spin_rate: float = 0.0) -> np.ndarray:
    """In-plane vibration frequencies about the steady spin ``Ω`` (ascending) [rad/s].

    Linearizes the rotating-frame equation about :func:`steady_spin_state`:
    ``M δd̈ + 2Ω M_J δḋ + (K_T − Ω² M) δd = 0``, condenses the massless
    rotations statically, and solves the gyroscopic eigenproblem in state space
    (bending and axial modes together; Coriolis coupling included).
    """
    d = steady_spin_state(beam, spin_rate)
    mdiag = beam.mass_diagonal()
    _, k_t = beam.internal_force(d)
    stiffness = k_t - spin_rate**2 * np.diag(mdiag)
    gyro = 2.0 * spin_rate * beam.spin_coupling()
    trans = np.flatnonzero(mdiag > 0)
    rot = np.flatnonzero(mdiag == 0)
    k_tt = stiffness[np.ix_(trans, trans)]
    k_tr = stiffness[np.ix_(trans, rot)]
    k_rr = stiffness[np.ix_(rot, rot)]
    k_c = k_tt - k_tr @ np.linalg.solve(k_rr, k_tr.T)
    m_inv = 1.0 / mdiag[trans]
    g_tt = gyro[np.ix_(trans, trans)]
    nt = trans.size
    state = np.block(
        [[np.zeros((nt, nt)), np.eye(nt)], [-m_inv[:, None] * k_c, -m_inv[:, None] * g_tt]]
    )
    eig = np.linalg.eigvals(state)
    freqs = np.sort(np.abs(eig.imag[eig.imag > 0]))
    return freqs


def euler_bernoulli_roots(count: int) -> np.ndarray:
    """First ``count`` roots ``β_n L`` of ``cos x cosh x = −1`` (clamped–free beam)."""
    roots = []
    for n in range(1, count + 1):
        guess = (n - 0.5) * math.pi
        roots.append(
            brentq(lambda x: math.cos(x) * math.cosh(x) + 1.0, guess - 0.6, guess + 0.6, xtol=1e-14)
        )
    return np.asarray(roots)


def spin_up_reference_from_files(
    spec_data: dict, scene_data: dict, n_elements: int, step: float, duration: float, **options
) -> PlanarBeamResult:
    """Run the reference for a beam spec and a spin-up scene, both parsed TOML.

    Reads only numbers (tube length and section, E, ρ; Ω and T of Eq. 1) — no code
    of the model under test — and simulates :func:`simulate_spin` with ``step``.
    The spec's first ``[groups]`` table must be the tube beam; the scene's spin axis
    must be normal to the beam (in-plane bending).
    """
    material = next(iter(spec_data["materials"].values()))
    section = next(iter(spec_data["groups"].values()))["section"]
    beam = PlanarBeam.tube(
        spec_data["geometry"]["parameters"]["length"],
        n_elements,
        outer_diameter=section["outer_diameter"],
        wall=section["wall"],
        youngs_modulus=material["E"],
        density=material["rho"],
    )
    spin = scene_data["motion"]
    if spin["axis"] != [0.0, 0.0, 1.0]:
        raise ValueError("the planar reference spins the beam about b3 (in-plane bending)")

    def rate(t: float) -> tuple[float, float]:
        return spin_up(t, spin["final_rate"], spin["rise_time"])

    return simulate_spin(beam, rate, duration, step, **options)

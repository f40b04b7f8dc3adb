"""Equations of motion: structure checks against independent constructions."""

import numpy as np
import pytest

from flexbody.core.model import FlexibleBodyModel
from flexbody.dynamics import equations as eqs
from flexbody.dynamics.kinematics import FrameHistory, load_coefficients, unit_force_fields
from flexbody.dynamics.motion import FrameState

from ..reference_models import beam_reference

RNG = np.random.default_rng(7)


def _particle_body(n_points=7, nu=3, rng=RNG):
    """Random point masses with modal field φ and a quadratic field u₂ = ½ qᵀA q."""
    mp = rng.uniform(0.5, 2.0, n_points)
    r = rng.normal(size=(n_points, 3))
    phi = 0.5 * rng.normal(size=(n_points, 3, nu))
    a = rng.normal(size=(n_points, 3, nu, nu))
    a = 0.5 * (a + np.swapaxes(a, 2, 3))
    x = unit_force_fields(r)
    s = np.zeros((21, nu, nu))
    # ∫ X⁽ᵏ⁾·u₂ dm = ½ qᵀ S⁽ᵏ⁾ q
    s[:12] = np.einsum("p,pka,paij->kij", mp, x, a)
    model = FlexibleBodyModel.from_arrays(
        omega=[1.0, 2.0, 3.0],
        mass=mp.sum(),
        first_moment=mp @ r,
        inertia=np.einsum("p,pab->ab", mp, (r**2).sum(1)[:, None, None] * np.eye(3))
        - np.einsum("p,pa,pb->ab", mp, r, r),
        modal_momentum=np.einsum("p,paj->ja", mp, phi),
        modal_first_moment=np.einsum("p,paj,pb->jab", mp, phi, r),
        modal_second_moment=np.einsum("p,paj,pbk->jkab", mp, phi, phi),
        motion_stiffness=s,
    )
    return model, (mp, r, phi, a)


def test_kinetic_energy_matches_particles_to_second_order():
    # T of the particle system with displacement Φq + u₂ versus ½uᵀM(q)u. The
    # model keeps T exactly to second order in q, so the difference must fall
    # like ε³ (or faster): checked as a ratio between ε = 1e-2 and 1e-3 along one
    # direction of (q, q̇): ε³ predicts 1e-3, 2e-3 allows the O(ε⁴) part (measured
    # 1.04e-3; the difference at ε = 1e-3, 3.5e-9, is far above round-off). Body and
    # direction come from their own generator: with fresh draws per ε and per run
    # (as before) the ratio between 1e-1 and 1e-2 exceeded 2e-3 for a few per cent of
    # the draws, which made the test depend on the tests run before it.
    rng = np.random.default_rng(41)
    model, (mp, r, phi, a) = _particle_body(rng=rng)
    q_dir, u_dir = rng.normal(size=3), rng.normal(size=9)
    terms = eqs.body_terms(model)
    modal_mass = np.einsum("p,pai,paj->ij", mp, phi, phi)

    def exact(q, u):
        v, w, qd = u[:3], u[3:6], u[6:]
        disp = phi @ q + 0.5 * np.einsum("i,paij,j->pa", q, a, q)
        rate = phi @ qd + np.einsum("i,paij,j->pa", qd, a, q)
        vel = v + np.cross(w, r + disp) + rate
        return 0.5 * np.einsum("p,pa,pa->", mp, vel, vel)

    errors = []
    for eps in (1e-2, 1e-3):
        q = eps * q_dir
        u = u_dir.copy()
        u[6:] *= eps
        m = eqs.mass_matrix(terms, q)
        m[6:, 6:] = modal_mass  # the particles are not mass-normalized
        errors.append(abs(exact(q, u) - 0.5 * u @ m @ u))
    assert errors[1] < errors[0] * 2e-3, errors[1] / errors[0]


def test_velocity_terms_are_the_lagrangian_ones():
    # Kirchhoff/Hamel equations built by finite differences of T = ½uᵀM(q)u:
    # n = Ṁu + (ω×p, ω×π + v×p, −∂T/∂q) + Λq + damping. FD step 1e-6 gives
    # ~1e-9 error on O(10–100) entries: tolerance 1e-7 absolute.
    model, _ = _particle_body()
    for ms in (True, False):
        terms = eqs.body_terms(model, motion_stiffness=ms, damping_ratio=0.03)
        q, u = RNG.normal(size=3), RNG.normal(size=9)
        v, w, qd = u[:3], u[3:6], u[6:]
        h = 1e-6
        e = np.eye(3)
        dm = [
            (eqs.mass_matrix(terms, q + h * e[j]) - eqs.mass_matrix(terms, q - h * e[j])) / (2 * h)
            for j in range(3)
        ]
        mu = eqs.mass_matrix(terms, q) @ u
        p, pi = mu[:3], mu[3:6]
        dtdq = np.array([0.5 * u @ dm[j] @ u for j in range(3)])
        ref = sum(dm[j] * qd[j] for j in range(3)) @ u + np.concatenate(
            [np.cross(w, p), np.cross(w, pi) + np.cross(v, p), -dtdq + terms.stiffness * q]
        )
        ref[6:] += terms.damping * qd
        np.testing.assert_allclose(eqs.velocity_terms(terms, q, u), ref, atol=1e-7)
        m = eqs.mass_matrix(terms, q)
        np.testing.assert_allclose(m, m.T, atol=1e-14)


def test_modal_rows_reduce_to_paper_eq40():
    # The modal rows of M u̇ = f with B's motion given equal the explicit LTV
    # form q̈ + Gq̇ + Kq = r with K containing Σ A_k S⁽ᵏ⁾ (A_k from kinematics).
    model, _ = _particle_body()
    for ms in (True, False):
        terms = eqs.body_terms(model, motion_stiffness=ms, damping_ratio=0.05)
        q, qd = RNG.normal(size=(2, 3))
        st = FrameState(*RNG.normal(size=(4, 3)))
        m, f = eqs.mass_and_right_hand_side(
            terms, q, np.concatenate([st.velocity, st.angular_velocity, qd])
        )
        rigid = np.concatenate([st.velocity_rate, st.angular_acceleration])
        generic = f[6:] - m[6:, :6] @ rigid
        explicit = eqs.prescribed_modal_accelerations(terms, st, q, qd)
        np.testing.assert_allclose(generic, explicit, atol=1e-12)
        # and the motion-stiffness part is literally Σ A_k S⁽ᵏ⁾ q
        g, k, _ = eqs.prescribed_modal_system(terms, st)
        k_conv = eqs.prescribed_modal_system(eqs.body_terms(model, motion_stiffness=False), st)[1]
        coeff = load_coefficients(
            st.angular_velocity, st.angular_acceleration, st.origin_acceleration
        )
        expect = np.einsum("k,kij->ij", coeff, model.motion_stiffness) if ms else 0.0
        np.testing.assert_allclose(k - k_conv, expect, atol=1e-12)


def test_modal_forcing_cross_check_with_beam():
    # C_i·a0 + D:D_i = −Σ_k A_k modal_forcing[i, k], the forcing computed by the
    # reference FE as −Φᵀ M X⁽ᵏ⁾ (not from C, D). Round-off tolerance.
    model = beam_reference.cantilever(n_elements=6, n_modes_per_plane=3, ei_flap=2.0).model
    for _ in range(10):
        w, al, a0 = RNG.normal(size=(3, 3))
        coeff = load_coefficients(w, al, a0)
        d = coeff[3:12].reshape(3, 3).T
        lhs = model.modal_momentum @ a0 + np.einsum("ab,iab->i", d, model.modal_first_moment)
        np.testing.assert_allclose(lhs, -model.modal_forcing @ coeff, atol=1e-12)


# ----------------------------------------------------------------------------------
# The one-state implementation the project had before issue 23 (per instant, 3-vectors,
# the full mass matrix formed; only kinematics.couple_quadratic_matrix written out as
# _former_w_matrix), kept as an independent reference: the equations are now one
# batched implementation and the one-state functions are its n = 1 case, so this is
# what shows that nothing changed.
def _former_cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


_FORMER_EPS = np.zeros((3, 3, 3))
_FORMER_EPS[0, 1, 2] = _FORMER_EPS[1, 2, 0] = _FORMER_EPS[2, 0, 1] = 1.0
_FORMER_EPS[0, 2, 1] = _FORMER_EPS[2, 1, 0] = _FORMER_EPS[1, 0, 2] = -1.0


def _former_p_matrix(x):
    return np.swapaxes(x[..., 3:12].reshape(x.shape[:-1] + (3, 3)), -1, -2)


def _former_w_matrix(c):
    # couple_quadratic_matrix written out: ωᵀWω = c16 ω1ω2 + c17 ω2ω3 + c18 ω3ω1
    # + c19 (ω1²−ω2²) + c20 (ω2²−ω3²) + c21 (ω3²−ω1²), symmetric W
    c = np.asarray(c)
    w = np.zeros(c.shape[:-1] + (3, 3))
    w[..., 0, 1] = w[..., 1, 0] = 0.5 * c[..., 0]
    w[..., 1, 2] = w[..., 2, 1] = 0.5 * c[..., 1]
    w[..., 0, 2] = w[..., 2, 0] = 0.5 * c[..., 2]
    w[..., 0, 0] = c[..., 3] - c[..., 5]
    w[..., 1, 1] = c[..., 4] - c[..., 3]
    w[..., 2, 2] = c[..., 5] - c[..., 4]
    return w


def _former_inertia_map(x):
    p = _former_p_matrix(x)
    tr = np.trace(p, axis1=-2, axis2=-1)[..., None, None]
    return 2.0 * tr * np.eye(3) - p - np.swapaxes(p, -1, -2) - 2.0 * _former_w_matrix(x[..., 15:21])


def _former_angular_map(x):
    return np.einsum("abc,...cb->...a", _FORMER_EPS, _former_p_matrix(x)) + x[..., 12:15]


def _former_configuration(terms, q):
    nu = terms.n_modes
    s = terms.first_moment + terms.modal_momentum.T @ q
    b = terms.modal_momentum.T
    j1 = terms.inertia_first_order.reshape(nu, 9)
    j2q = (q @ terms.inertia_second_order.reshape(nu, nu * 9)).reshape(nu, 9)
    j = terms.inertia + (q @ j1 + q @ j2q).reshape(3, 3)
    dj = j1 + j2q + np.tensordot(terms.inertia_second_order, q, axes=([1], [0])).reshape(nu, 9)
    dj = dj.reshape(nu, 3, 3)
    h = terms.modal_angular_momentum.T + np.tensordot(q, terms.modal_cross_moment, axes=1).T
    if terms.motion_stiffness is not None:
        sq = terms.motion_stiffness @ q
        quad = 0.5 * sq @ q
        s = s + quad[0:3]
        b = b + sq[0:3]
        jm = _former_inertia_map(np.concatenate([quad[None, :], sq.T]))
        j = j + jm[0]
        dj = dj + jm[1:]
        h = h + _former_angular_map(sq.T).T
    return s, b, j, dj, h


def _former_mass(terms, cfg):
    s, b, j, _, h = cfg
    nu = terms.n_modes
    m = np.zeros((6 + nu, 6 + nu))
    m[0:3, 0:3] = terms.mass * np.eye(3)
    sx = np.array([[0.0, -s[2], s[1]], [s[2], 0.0, -s[0]], [-s[1], s[0], 0.0]])
    m[0:3, 3:6], m[3:6, 0:3] = -sx, sx
    m[0:3, 6:], m[6:, 0:3] = b, b.T
    m[3:6, 3:6] = j
    m[3:6, 6:], m[6:, 3:6] = h, h.T
    m[6:, 6:] = np.eye(nu)
    return m


def _former_velocity_terms(terms, q, u, cfg):
    s, b, j, dj, h = cfg
    v, w, qd = u[0:3], u[3:6], u[6:]
    cross = _former_cross
    wxv = cross(w, v)
    n_v = terms.mass * wxv + cross(w, cross(w, s)) + 2.0 * cross(w, b @ qd)
    jdot = (qd @ dj.reshape(-1, 9)).reshape(3, 3)
    n_w = cross(s, wxv) + cross(w, j @ w) + jdot @ w + cross(w, h @ qd)
    n_q = 2.0 * (terms.modal_cross_moment @ w).T @ qd + b.T @ wxv - 0.5 * (dj @ w) @ w
    n_q = n_q + terms.stiffness * q + terms.damping * qd
    if terms.motion_stiffness is not None:
        qsq = (terms.motion_stiffness @ qd) @ qd
        n_v = n_v + qsq[0:3]
        n_w = n_w + _former_angular_map(qsq)
    return np.concatenate([n_v, n_w, n_q])


def _former_prescribed_modal_system(terms, state, modal_force=None):
    from flexbody.dynamics.kinematics import couple_coefficients

    w, alpha = state.angular_velocity, state.angular_acceleration
    a0 = state.velocity_rate + _former_cross(w, state.velocity)
    nu = terms.n_modes
    centripetal = np.outer(w, w) - (w @ w) * np.eye(3)
    d_mat = centripetal + np.array(
        [[0.0, -alpha[2], alpha[1]], [alpha[2], 0.0, -alpha[0]], [-alpha[1], alpha[0], 0.0]]
    )
    g = 2.0 * (terms.modal_cross_moment @ w).T + np.diag(terms.damping)
    coeff = d_mat.ravel()
    if terms.motion_stiffness is not None:
        coeff = np.concatenate([coeff, a0, d_mat.T.ravel(), couple_coefficients(w, alpha)])
    k = (coeff @ terms.stiffness_basis).reshape(nu, nu) + np.diag(terms.stiffness)
    r = -terms.modal_momentum @ a0 - terms.modal_angular_momentum @ alpha
    r = r - terms.modal_first_moment.reshape(nu, 9) @ centripetal.ravel()
    r = r + (terms.rotary_quadratic @ w) @ w
    return g, k, r if modal_force is None else r + modal_force


def _former_frame_outputs(terms, state, q, qdot, qddot, force, torque):
    u = np.concatenate([state.velocity, state.angular_velocity, qdot])
    udot = np.concatenate([state.velocity_rate, state.angular_acceleration, qddot])
    cfg = _former_configuration(terms, q)
    m = _former_mass(terms, cfg)
    lhs = m[0:6] @ udot + _former_velocity_terms(terms, q, u, cfg)[0:6]
    mu = m @ u
    return lhs[0:3] - force, lhs[3:6] - torque, 0.5 * u @ mu, mu[0:3], mu[3:6]


def _rotary_particle_body(rng, nu=3):
    """Point masses with all 21 sets: u₂ moments for the force sets, random couple-set
    S⁽ᵏ⁾ and couple forcing (rotary terms W), modal angular momenta and cross moments."""
    base, (mp, r, phi, _) = _particle_body(nu=nu)
    s = base.motion_stiffness.copy()
    s[12:] = 0.1 * rng.normal(size=(9, nu, nu))
    return FlexibleBodyModel.from_arrays(
        omega=base.omega,
        mass=base.mass,
        first_moment=base.first_moment,
        inertia=base.inertia,
        modal_momentum=base.modal_momentum,
        modal_first_moment=base.modal_first_moment,
        modal_second_moment=base.modal_second_moment,
        modal_angular_momentum=np.einsum("p,pbj->jb", mp, np.cross(r[:, :, None], phi, axis=1)),
        modal_cross_moment=np.einsum("p,abc,pbj,pck->jka", mp, _FORMER_EPS, phi, phi),
        modal_forcing=0.1 * rng.normal(size=(nu, 21)),
        motion_stiffness=s,
    )


@pytest.mark.parametrize("motion_stiffness", [True, False])
def test_one_and_many_states_equal_the_former_one_state_equations(motion_stiffness):
    # The batched equations (n = 6 random states) and their n = 1 views against the
    # former per-instant implementation above, with all 21 sets, rotary terms, damping
    # and external loads. Tolerance 1e-12 of each quantity's largest entry: the same
    # sums in another association (einsum, matrix products over stacked arrays) differ
    # by a few 1e-16 per operation over ~100 terms; a wrong or missing term is O(1).
    rng = np.random.default_rng(23)
    model = _rotary_particle_body(rng)
    terms = eqs.body_terms(model, motion_stiffness=motion_stiffness, damping_ratio=0.04)
    n = 6
    q, qd, qdd = (0.3 * rng.normal(size=(n, 3)) for _ in range(3))
    frame = [rng.normal(size=(n, 3)) for _ in range(4)]
    force, torque, modal = rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    speeds = np.concatenate([frame[0], frame[2], qd], axis=1)
    gen = np.concatenate([force, torque, modal], axis=1)

    def same(got, want):
        want = np.asarray(want)
        scale = max(float(np.max(np.abs(want))), 1e-300)
        assert np.max(np.abs(np.asarray(got) - want)) <= 1e-12 * scale

    hist = FrameHistory(*frame)
    m_all, f_all = eqs.mass_and_right_hand_side_batch(terms, q, speeds, generalized_forces=gen)
    g_all, k_all, r_all = eqs.prescribed_modal_system_batch(terms, hist, modal)
    out_all = eqs.frame_outputs_batch(terms, hist, q, qd, qdd, force=force, torque=torque)
    for i in range(n):
        st = FrameState(*(a[i] for a in frame))
        cfg = _former_configuration(terms, q[i])
        m_ref = _former_mass(terms, cfg)
        n_ref = _former_velocity_terms(terms, q[i], speeds[i], cfg)
        loads = dict(force=force[i], torque=torque[i], modal_force=modal[i])
        for m, f in (
            (m_all[i], f_all[i]),
            eqs.mass_and_right_hand_side(terms, q[i], speeds[i], **loads),
        ):
            same(m, m_ref)
            same(f, gen[i] - n_ref)
        same(eqs.mass_matrix(terms, q[i]), m_ref)
        same(eqs.velocity_terms(terms, q[i], speeds[i]), n_ref)
        same(eqs.right_hand_side(terms, q[i], speeds[i], **loads), gen[i] - n_ref)
        same(
            eqs.speed_derivatives(terms, q[i], speeds[i], **loads),
            np.linalg.solve(m_ref, gen[i] - n_ref),
        )
        same(eqs.kinetic_energy(terms, q[i], speeds[i]), 0.5 * speeds[i] @ m_ref @ speeds[i])
        same(np.concatenate(eqs.momenta(terms, q[i], speeds[i])), (m_ref @ speeds[i])[0:6])
        sys_ref = _former_prescribed_modal_system(terms, st, modal[i])
        for got in (
            (g_all[i], k_all[i], r_all[i]),
            eqs.prescribed_modal_system(terms, st, modal[i]),
        ):
            for a, b in zip(got, sys_ref, strict=True):
                same(a, b)
        g_ref, k_ref, r_ref = sys_ref
        same(
            eqs.prescribed_modal_accelerations(terms, st, q[i], qd[i], modal[i]),
            r_ref - g_ref @ qd[i] - k_ref @ q[i],
        )
        out_ref = _former_frame_outputs(terms, st, q[i], qd[i], qdd[i], force[i], torque[i])
        one = eqs.frame_outputs(terms, st, q[i], qd[i], qdd[i], force=force[i], torque=torque[i])
        for k, want in enumerate(out_ref):
            same(out_all[k][i], want)
            same(one[k], want)
        same(
            np.concatenate(eqs.hub_loads(terms, st, q[i], qd[i], qdd[i])),
            (np.concatenate(_former_frame_outputs(terms, st, q[i], qd[i], qdd[i], 0.0, 0.0)[:2])),
        )


def test_hub_outputs_in_blocks_equal_the_former_one_state_equations(monkeypatch):
    # frame_outputs_batch splits long histories into blocks of rows: 11 states in blocks
    # of 4 (a remainder block of 3), with a per-instant force and a constant torque,
    # against the former per-instant implementation (tolerance as above).
    monkeypatch.setattr(eqs, "_OUTPUT_BLOCK", 4)
    rng = np.random.default_rng(7)
    terms = eqs.body_terms(_rotary_particle_body(rng), motion_stiffness=True)
    n = 11
    q, qd, qdd = (0.3 * rng.normal(size=(n, 3)) for _ in range(3))
    frame = [rng.normal(size=(n, 3)) for _ in range(4)]
    force, torque = rng.normal(size=(n, 3)), rng.normal(size=3)
    out = eqs.frame_outputs_batch(
        terms, FrameHistory(*frame), q, qd, qdd, force=force, torque=torque
    )
    for i in range(n):
        st = FrameState(*(a[i] for a in frame))
        want = _former_frame_outputs(terms, st, q[i], qd[i], qdd[i], force[i], torque)
        for k, ref in enumerate(want):
            scale = max(float(np.max(np.abs(ref))), 1e-300)
            assert np.max(np.abs(out[k][i] - ref)) <= 1e-12 * scale

"""The solid-mesh FFRF deck study (validation/ffrf_deck.py, docs/exudyn_formulation.md "FFRF
deck").

Without the mesher: the solid's beam properties equal the section's where a rectangle can match
them; the rectangle's torsion constant against Timoshenko & Goodier's table; the Timoshenko
closed form against its Euler-Bernoulli limit and its first-order shear correction; the FE
reference's mode families against the Euler-Bernoulli closed forms.  With the mesher
(``pip install ngsolve``, not a dependency of the package; skipped otherwise): Exudyn's FFRF frequencies equal
the numpy linearisation of the same reduced deck, and its first vertical and axial modes lie on
the solid's closed forms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vbi_exudyn import table1_section
from vbi_exudyn.validation import ffrf_deck as fd

#: [-] the section's properties rebuilt from the solid: one product and one square root
ROUND_OFF = 1e-12
#: [-] Timoshenko & Goodier's table of J / (b h^3) is printed to three digits
TABLE_DIGITS = 1e-3
#: [-] mode families: the FE's Euler-Bernoulli modes against the closed forms at 160 elements
#: (Hermite bending h^4, linear torsion and axial rods h^2: < 1e-4 on the first six)
FE_CONVERGED = 1e-4
#: [-] the Timoshenko series' static shear part after TIMOSHENKO_SERIES_MODES terms (its tail
#: falls as 1/N: measured 1.8e-3 short at 400)
SHEAR_SERIES_TAIL = 5e-3
#: [m] the coarse mesh of the mesher test (1885 nodes: ~15 s)
COARSE_MAXH = 2.0
#: [-] the FFRF deck's first vertical and axial modes against the solid's closed forms on the
#: coarse mesh: measured 2.6e-3 and 3.2e-3 (the mesh converges from above)
COARSE_TO_CLOSED_FORM = 1e-2
#: [-] Exudyn's eigen-analysis of the FFRF item against the numpy linearisation (both dense,
#: measured 2.9e-12)
SAME_MODEL = 1e-8


def test_the_solid_matches_the_section_except_torsion():
    sec = table1_section()
    solid = fd.equivalent_solid(sec)
    for got, want in ((solid.E * solid.area, sec.E * sec.A), (solid.E * solid.Iy, sec.E * sec.Iy),
                      (solid.E * solid.Iz, sec.E * sec.Iz),
                      (solid.density * solid.area, sec.mass_per_length),
                      (solid.density * (solid.Iy + solid.Iz), sec.polar_mass)):
        assert got == pytest.approx(want, rel=ROUND_OFF)
    fe = solid.fe_section()
    assert fe.shear_modulus * fe.J == pytest.approx(solid.G * solid.J, rel=ROUND_OFF)
    assert fe.J > 1.5 * sec.J  # what a rectangle cannot match: its J is 1.6 x Table 1's


@pytest.mark.parametrize("ratio, beta", [(1.0, 0.141), (2.0, 0.229), (3.0, 0.263),
                                         (10.0, 0.312)])
def test_rectangle_torsion_constant_against_timoshenko_goodier(ratio, beta):
    J = fd.rectangle_torsion_constant(ratio * 2.0, 2.0)
    assert J / (ratio * 2.0 * 2.0**3) == pytest.approx(beta, abs=TABLE_DIGITS / 2 + 1e-4)


def test_timoshenko_closed_form_limits():
    E, nu, rho, L = 3e10, 0.2, 2500.0, 30.0
    G, k = E / (2 * (1 + nu)), fd.cowper_shear_coefficient(nu)
    assert k == pytest.approx(12.0 / 14.2, rel=ROUND_OFF)
    for n in (1, 3):
        # Euler-Bernoulli limit: a stiff shear and a tiny rotary inertia, which still lowers
        # the frequency by (1/2) (n pi r / L)^2 (5e-8 at n = 3)
        A, Iz = 1.0, 1e-6
        eb = fd.euler_bernoulli_simply_supported(n, L, E * Iz, rho * A)
        rotary = (n * math.pi / L) ** 2 * Iz / A
        assert fd.timoshenko_simply_supported(n, L, E, 1e6 * G, k, rho, A, Iz) == \
            pytest.approx(eb, rel=rotary)
        # first-order correction -(1/2) (n pi r / L)^2 (1 + E / (k G)), error O((r/L)^4)
        Iz = 1e-3
        r2 = Iz / A
        eps = (n * math.pi / L) ** 2 * r2 * (1.0 + E / (k * G))
        eb = fd.euler_bernoulli_simply_supported(n, L, E * Iz, rho * A)
        t = fd.timoshenko_simply_supported(n, L, E, G, k, rho, A, Iz)
        assert t / eb - 1.0 == pytest.approx(-0.5 * eps, rel=2 * eps)


def test_fe_mode_families_against_euler_bernoulli():
    sec = table1_section()
    modes = fd.fe_modes(sec, n_modes=6)
    assert modes.families == ("vertical", "torsion", "lateral", "vertical", "axial", "torsion")
    assert np.all(modes.shares > 0.99)
    m, L = sec.mass_per_length, fd.SPAN
    closed = {"vertical": [fd.euler_bernoulli_simply_supported(n, L, sec.E * sec.Iz, m)
                           for n in (1, 2)],
              "lateral": [fd.euler_bernoulli_simply_supported(1, L, sec.E * sec.Iy, m)],
              "torsion": [n / (2 * L) * math.sqrt(sec.shear_modulus * sec.J / sec.polar_mass)
                          for n in (1, 2)],
              "axial": [1 / (4 * L) * math.sqrt(sec.E * sec.A / m)]}
    for family, want in closed.items():
        np.testing.assert_allclose(modes.of(family), want, rtol=FE_CONVERGED)


def test_mesher_missing_is_named(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_ngsolve(name, *args, **kwargs):
        if name == "ngsolve" or name.startswith("netgen"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ngsolve)
    with pytest.raises(ImportError, match=r"pip install ngsolve"):
        fd.mesh_deck(fd.equivalent_solid(table1_section()), COARSE_MAXH)


def test_ffrf_deck_on_a_coarse_mesh():
    pytest.importorskip("ngsolve")
    solid = fd.equivalent_solid(table1_section())
    deck = fd.mesh_deck(solid, COARSE_MAXH, cb_modes=20)
    f_exudyn, _ = fd.ffrf_frequencies(deck)
    modes, _ = fd.linear_modes(deck)
    n = 20
    np.testing.assert_allclose(f_exudyn[:n], modes.frequencies_hz[:n], rtol=SAME_MODEL)
    for family in ("vertical", "axial"):
        first = modes.of(family)[0]
        assert first / solid.closed_forms(1)[family] - 1.0 == pytest.approx(
            0.0, abs=COARSE_TO_CLOSED_FORM)


def test_timoshenko_moving_force_tends_to_fryba():
    """With a stiff shear and a tiny rotary inertia the series is Fryba's Euler-Bernoulli one;
    with the solid's own, its quasi-static peak grows by the shear flexibility of a midspan
    point load, 12 E I / (k G A L^2) (3.8 % here)."""
    from vbi_exudyn.validation.references import fryba_moving_force

    sec = table1_section()
    solid = fd.equivalent_solid(sec)
    stiff = fd.SolidDeck(length=solid.length, height=solid.height * 1e-3,
                         width=solid.width, E=solid.E * 1e9, density=solid.density * 1e3,
                         nu=solid.nu, section=sec)  # same E I and m, r -> 0, k G A -> huge
    v, t = 83.3, np.linspace(0.0, 0.5, 251)
    want = fryba_moving_force(t, P=1e5, v=v, L=solid.length, EI=sec.E * sec.Iz,
                              mu=sec.mass_per_length, n_modes=100)
    got = fd.timoshenko_moving_force(t, stiff, load=1e5, speed=v, n_modes=100)
    assert np.max(np.abs(got - want)) < 1e-4 * np.max(np.abs(want))
    slow = 0.05  # [m/s] quasi-static (v / (2 f1 L) = 2e-4): the static midspan deflection
    t_mid = np.array([solid.length / 2 / slow])
    eb = fryba_moving_force(t_mid, P=1e5, v=slow, L=solid.length, EI=sec.E * sec.Iz,
                            mu=sec.mass_per_length)[0]
    shear = 12 * solid.E * solid.Iz / (fd.cowper_shear_coefficient(solid.nu) * solid.G
                                       * solid.area * solid.length**2)
    timo = fd.timoshenko_moving_force(t_mid, solid, load=1e5, speed=slow)[0]
    # the series' tail after 400 modes: 7e-5 of the deflection, 2e-3 of the shear part
    assert timo / eb - 1.0 == pytest.approx(shear, rel=SHEAR_SERIES_TAIL)

r"""Self-excitations: rail irregularities (paper Sec. 2.4, Eqs. 25-26).

Convention (decided here, used by both formulations): the spectra S(Omega) are ONE-SIDED in the
spatial circular frequency Omega [rad/m], S in m^2/(rad/m), so that the variance of a profile
is the integral of S over the band,

    sigma^2 = int_{Omega_low}^{Omega_up} S(Omega) dOmega .

Eq. (25), r(s) = sqrt(2) sum_n A_n cos(Omega_n s + alpha_n) with A_n = sqrt(S(Omega_n) dOmega),
has exactly that variance in expectation (sum A_n^2 = sum S dOmega, the midpoint rule of the
integral).  The German high-speed spectra (Eq. 26; Guo et al. 2012, the paper's ref. [3]) are
given in this one-sided rad/m form; ../shared/reference/track_and_limits.md lists the constants.
A profile is the displacement of the rail head: elevation positive up (along the track normal),
alignment positive toward +Z^t; the contact condition is wheel = rail + profile.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbi_exudyn.specs._validate import Problems

#: [rad/m] German spectra break frequencies (Eq. 26; track_and_limits.md)
GERMAN_OMEGA_C, GERMAN_OMEGA_R, GERMAN_OMEGA_S = 0.8246, 0.0206, 0.4380
#: [m rad] German spectra roughness constants (vertical, alignment) per disturbance level
GERMAN_ROUGHNESS = {"german_low": (4.032e-7, 2.119e-7), "german_high": (1.080e-6, 6.125e-7)}
SPECTRA = tuple(GERMAN_ROUGHNESS)
#: [m] default wavelength band: 1-80 m, the band of high-speed track geometry standards that the
#: German spectra are commonly sampled in (reference: "wavelength bands in use: 1-80 m, ...")
DEFAULT_WAVELENGTHS = (1.0, 80.0)
#: [-] default number of harmonics: the midpoint rule of Eq. (25) then reproduces the band
#: variance to ~1e-4 (tested), far below the sampling scatter of one profile
DEFAULT_TERMS = 2000


def german_spectrum(omega: np.ndarray, roughness: float) -> np.ndarray:
    """Eq. (26): S(Omega) = A Oc^2 / ((Omega^2 + Or^2)(Omega^2 + Oc^2)) [m^2/(rad/m)]."""
    oc, orr = GERMAN_OMEGA_C, GERMAN_OMEGA_R
    w2 = np.asarray(omega, dtype=float) ** 2
    return roughness * oc**2 / ((w2 + orr**2) * (w2 + oc**2))


@dataclass(frozen=True, kw_only=True)
class Irregularities:
    """Rail elevation and alignment irregularities sampled by the spectral method (Eq. 25).

    One elevation profile acts on both rails and one alignment profile on the wheelset's
    tangential contact (the paper's r_cN and r_cT).
    """

    spectrum: str = "german_low"  #: [-] one of SPECTRA
    wavelengths: tuple[float, float] = DEFAULT_WAVELENGTHS  #: [m] (shortest, longest) wavelength
    n_terms: int = DEFAULT_TERMS  #: [-] harmonics N_c
    seed: int = 0  #: [-] seed of the random phases
    vertical: bool = True  #: [-] elevation irregularity on/off
    alignment: bool = True  #: [-] alignment irregularity on/off

    def __post_init__(self) -> None:
        object.__setattr__(self, "wavelengths", tuple(float(x) for x in self.wavelengths))
        p = Problems("Irregularities")
        if self.spectrum not in SPECTRA:
            p.add("spectrum", self.spectrum, f"must be one of {SPECTRA}")
        if len(self.wavelengths) != 2:
            p.add("wavelengths", self.wavelengths, "give (shortest, longest) [m]")
        else:
            p.all_positive("wavelengths", self.wavelengths)
            if not self.wavelengths[0] < self.wavelengths[1]:
                p.add("wavelengths", self.wavelengths, "the shortest must come first and be "
                      "shorter than the longest")
        p.positive_int("n_terms", self.n_terms)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            p.add("seed", self.seed, "must be an integer >= 0")
        p.raise_if_any()

    @property
    def band(self) -> tuple[float, float]:
        """[rad/m] (Omega_low, Omega_up) = 2 pi / (longest, shortest wavelength)."""
        return 2 * np.pi / self.wavelengths[1], 2 * np.pi / self.wavelengths[0]

    def sample(self) -> TrackProfiles:
        """Draw the profiles (the same seed gives the same profiles)."""
        rng = np.random.default_rng(self.seed)
        lo, up = self.band
        d = (up - lo) / self.n_terms
        omega = lo + (np.arange(self.n_terms) + 0.5) * d  # Eq. (25): midpoints of the band
        a_v, a_a = GERMAN_ROUGHNESS[self.spectrum]
        phases = rng.uniform(0.0, 2 * np.pi, size=(2, self.n_terms))
        amp = [np.sqrt(german_spectrum(omega, a) * d) if on else np.zeros(self.n_terms)
               for a, on in ((a_v, self.vertical), (a_a, self.alignment))]
        return TrackProfiles(omega=omega, vertical=Profile(omega, amp[0], phases[0]),
                             alignment=Profile(omega, amp[1], phases[1]))


@dataclass(frozen=True)
class Profile:
    """r(s) = sqrt(2) sum A_n cos(Omega_n s + alpha_n) with analytic arc derivatives."""

    omega: np.ndarray  #: [rad/m] (N,)
    amplitude: np.ndarray  #: [m] (N,) A_n
    phase: np.ndarray  #: [rad] (N,)

    def __call__(self, s, derivative: int = 0) -> np.ndarray:
        """r, r' or r'' [m, -, 1/m] at arc positions ``s`` (any shape)."""
        s = np.asarray(s, dtype=float)
        arg = np.multiply.outer(s, self.omega) + self.phase
        a = np.sqrt(2.0) * self.amplitude * self.omega**derivative
        trig = (np.cos, lambda x: -np.sin(x), lambda x: -np.cos(x))[derivative]
        return trig(arg) @ a

    @property
    def variance(self) -> float:
        """[m^2] expected variance sum A_n^2."""
        return float(np.sum(self.amplitude**2))


@dataclass(frozen=True)
class TrackProfiles:
    """The sampled profiles of one scenario, fed unchanged to every formulation."""

    omega: np.ndarray
    vertical: Profile
    alignment: Profile


#: [m] hunting amplitude A_s (paper Sec. 2.5, after Guo et al. 2012)
HUNTING_AMPLITUDE = 3e-3
#: [-] effective conicity of a new wheel profile (paper Sec. 2.5)
NEW_WHEEL_CONICITY = 1.0 / 20.0


def klingel_wavelength(half_gauge: float, wheel_radius: float, conicity: float) -> float:
    """Eq. (28): L_H = 2 pi sqrt(l_a r_w / mu) [m] (Klingel's kinematic hunting wavelength)."""
    return 2.0 * np.pi * np.sqrt(half_gauge * wheel_radius / conicity)


@dataclass(frozen=True, kw_only=True)
class Hunting:
    """Kinematic hunting of every 3D wheelset (paper Sec. 2.5, Eqs. 27-29).

    Each wheelset moves laterally relative to the rails by y_H = A_s sin(2 pi s / L_H + alpha_H)
    (Eq. 27) with Klingel's wavelength L_H (Eq. 28) and its own random phase alpha_H, and rolls
    by phi_h = y_H mu / l_a (Eq. 29), which tilts its contact directions (Gamma, Eq. 18).
    """

    amplitude: float = HUNTING_AMPLITUDE  #: [m] A_s
    conicity: float = NEW_WHEEL_CONICITY  #: [-] effective conicity mu
    seed: int = 0  #: [-] seed of the phases alpha_H (one per wheelset, running order)

    def __post_init__(self) -> None:
        p = Problems("Hunting")
        p.non_negative("amplitude", self.amplitude)
        p.in_range("conicity", self.conicity, 0.0, 1.0, "an effective conicity is a small slope")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            p.add("seed", self.seed, "must be an integer >= 0")
        p.raise_if_any()

    def phases(self, count: int) -> np.ndarray:
        """[rad] (count,) phases alpha_H, uniform in [0, 2 pi), the same for the same seed."""
        return np.random.default_rng(self.seed).uniform(0.0, 2 * np.pi, size=count)


__all__ = ["DEFAULT_TERMS", "HUNTING_AMPLITUDE", "Hunting", "NEW_WHEEL_CONICITY",
           "klingel_wavelength", "DEFAULT_WAVELENGTHS", "SPECTRA", "Irregularities", "Profile",
           "TrackProfiles", "german_spectrum"]

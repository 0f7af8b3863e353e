r"""Named vehicle parameter sets from public sources (``/work/shared/reference/vehicles.md``).

Sets and sources
----------------
* ``zhai_passenger`` (DEFAULT), ``zhai_power``: W. Zhai, *Vehicle-track coupled dynamics:
  theory and applications*, appendix tables, high-speed passenger car and power car.  Zhai's axes
  are x along, y lateral, z vertical, so his (J_x, J_y, J_z) = our (roll, pitch, yaw) and his
  (K_x, K_y, K_z) = our (x, z, y).  Primary values per axle box, secondary per bogie side.
  Heights (car CG 1.415 m above the secondary suspension, secondary 0.081 m *below* the bogie
  CG, bogie CG 0.14 m above the axle) and the lateral half spacing 0.978 m of both suspension
  stages are those the same source uses with the passenger car; we use them for the power car
  too (assumption: the source gives no separate heights).
* ``ice_trailer``, ``ice_power``: ICE-type trailer and power car of a public MATLAB 3D
  train-bridge model ("ICE train parameters").  Values "per side": for the primary stage we read
  this as per axle box (each side of a wheelset), for the secondary as per bogie side; the
  resulting bounce frequencies (car ~0.9-1.0 Hz, bogie ~5-8 Hz) are typical of such cars.
* ``sks300_half_car``: the Shinkansen SKS-300 vertical set (Wu & Yang 2003; the vertical
  subset of Yang, Yau & Wu 2004, the paper's vehicle source) reduced to a :class:`HalfCar`.
* ``hslm_a1`` .. ``hslm_a10``: the Eurocode HSLM-A trains (EN 1991-2, Annex E) as
  :class:`MovingForce`.

Why the default is Zhai's passenger car: it is the only complete set whose per-axle-box /
per-side basis, axes and heights are stated by one textbook source, it has all three primary
and secondary stiffnesses (set A lacks the longitudinal ones, which carry the yaw and pitch
coupling), and its masses and spacings (34 t body, l_c = 9 m, r_w = 0.4575 m) are those of a
typical high-speed passenger coach like the paper's 27-DOF vehicle.

Values a source does not give (each marked ``# assumed`` below): primary longitudinal and
lateral damping 0 (no such dampers in the source models; the vertical damper acts alone);
secondary longitudinal damping 0 (yaw dampers not modelled in the sources); for set A the
longitudinal stiffness of both stages equals the lateral one (rubber/air springs of roughly
isotropic shear stiffness) and the primary/secondary half spacings are read as 1.0 / 0.95 m.
"""

from __future__ import annotations

from collections.abc import Callable

from vbi_exudyn.specs.vehicle import Car3D, HalfCar, MovingForce

_ZHAI = ("W. Zhai, Vehicle-track coupled dynamics: theory and applications, appendix tables "
         "(high-speed {which}); heights and suspension spacing as used with the passenger car")
_ICE = ("Public MATLAB model of a 3D train-bridge system, 'ICE train parameters' ({which}); "
        "primary values per axle box, secondary per bogie side; wheelset yaw inertia not "
        "published, assumed equal to the roll inertia")

#: [m] Zhai's set-B heights and suspension half spacing (reference/vehicles.md, set B)
_ZHAI_H_CS, _ZHAI_H_SB, _ZHAI_H_BA, _ZHAI_HALF_SPACING = 1.415, -0.081, 0.14, 0.978


def zhai_passenger() -> Car3D:
    """Zhai's high-speed passenger car (set B), the default 3D vehicle."""
    return Car3D(
        name="Zhai high-speed passenger car", source=_ZHAI.format(which="passenger car"),
        car_mass=34_000.0,
        # (Jx, Jz, Jy): roll, yaw, pitch as published.  They break the rigid-body triangle
        # inequality J_pitch <= J_roll + J_yaw by 5 % (J_roll + J_yaw - J_pitch = 2 int z^2 dm
        # >= 0; the published J_roll probably omits the lateral spread of the mass), which is
        # why Exudyn warns at every run; kept as published, not tuned: each enters its own DOF
        car_inertia=(7.506e4, 2.086e6, 2.277e6),
        bogie_mass=3_000.0,
        bogie_inertia=(2_260.0, 3_160.0, 2_710.0),  # (Jx, Jz, Jy)
        wheelset_mass=1_400.0, wheelset_roll_inertia=915.0,
        wheelset_yaw_inertia=915.0,  # Jz of the wheelset (Zhai's z vertical: our yaw)
        primary_stiffness=(10e6, 0.55e6, 5e6),  # (Kx, Kz, Ky) per axle box
        primary_damping=(0.0, 6e3, 0.0),  # Cz -> our y; x and z assumed 0
        secondary_stiffness=(0.15e6, 0.4e6, 0.15e6),  # (Kx, Kz, Ky) per side
        secondary_damping=(0.0, 80e3, 60e3),  # (assumed 0, Cz, Cy)
        half_bogie_spacing=9.0, half_wheelbase=1.2,
        primary_half_spacing=_ZHAI_HALF_SPACING, secondary_half_spacing=_ZHAI_HALF_SPACING,
        car_cg_above_secondary=_ZHAI_H_CS, secondary_above_bogie_cg=_ZHAI_H_SB,
        bogie_cg_above_axle=_ZHAI_H_BA, wheel_radius=0.4575)


def zhai_power() -> Car3D:
    """Zhai's high-speed power car (set B); heights assumed equal to the passenger car's."""
    return Car3D(
        name="Zhai high-speed power car", source=_ZHAI.format(which="power car"),
        car_mass=59_364.2,
        car_inertia=(1.305e5, 1.796e6, 1.723e6),  # (Jx, Jz, Jy)
        bogie_mass=5_630.8,
        bogie_inertia=(2_202.0, 11_233.0, 9_487.0),  # (Jx, Jz, Jy)
        wheelset_mass=1_843.5, wheelset_roll_inertia=1_263.0,
        wheelset_yaw_inertia=1_285.0,  # Jz of the wheelset (Zhai's z vertical: our yaw)
        primary_stiffness=(30.8e6, 2.3996e6, 4.878e6),  # (Kx, Kz, Ky) per axle box
        primary_damping=(0.0, 30e3, 0.0),  # Cz -> our y; x and z assumed 0
        secondary_stiffness=(0.3156e6, 0.8858e6, 0.3156e6),  # (Kx, Kz, Ky) per side
        secondary_damping=(0.0, 45e3, 50e3),  # (assumed 0, Cz, Cy)
        half_bogie_spacing=5.73, half_wheelbase=1.5,
        primary_half_spacing=_ZHAI_HALF_SPACING, secondary_half_spacing=_ZHAI_HALF_SPACING,
        car_cg_above_secondary=_ZHAI_H_CS, secondary_above_bogie_cg=_ZHAI_H_SB,
        bogie_cg_above_axle=_ZHAI_H_BA, wheel_radius=0.525)


#: [m] set A geometry shared by both ICE cars
_ICE_GEOMETRY = dict(half_bogie_spacing=8.6875, half_wheelbase=1.25,
                     primary_half_spacing=1.0, secondary_half_spacing=0.95,  # assumed reading
                     car_cg_above_secondary=0.8, wheel_radius=0.46, half_gauge=0.75)


def ice_trailer() -> Car3D:
    """ICE-type trailer car (set A)."""
    return Car3D(
        name="ICE trailer car", source=_ICE.format(which="trailer car"),
        car_mass=44_000.0,
        car_inertia=(1.0e5, 2.7e6, 2.7e6),  # (roll, yaw, pitch)
        bogie_mass=2_400.0, bogie_inertia=(2_400.0, 5_100.0, 5_400.0),
        wheelset_mass=2_400.0, wheelset_roll_inertia=1_200.0,
        wheelset_yaw_inertia=1_200.0,  # assumed = roll inertia (not in the source)
        primary_stiffness=(5.0e6, 7.0e5, 5.0e6),  # x assumed = lateral
        primary_damping=(0.0, 5.0e4, 0.0),  # lateral 0 as given; x assumed 0
        secondary_stiffness=(5.6e5, 3.0e5, 5.6e5),  # x assumed = lateral
        secondary_damping=(0.0, 6.0e4, 2.5e4),  # x assumed 0
        secondary_above_bogie_cg=0.2, bogie_cg_above_axle=0.1, **_ICE_GEOMETRY)


def ice_power() -> Car3D:
    """ICE-type power car (set A)."""
    return Car3D(
        name="ICE power car", source=_ICE.format(which="power car"),
        car_mass=48_000.0,
        car_inertia=(1.15e5, 2.7e6, 2.7e6),  # (roll, yaw, pitch)
        bogie_mass=3_200.0, bogie_inertia=(3_200.0, 6_800.0, 7_200.0),
        wheelset_mass=2_400.0, wheelset_roll_inertia=1_200.0,
        wheelset_yaw_inertia=1_200.0,  # assumed = roll inertia (not in the source)
        primary_stiffness=(3.0e6, 1.04e6, 3.0e6),  # x assumed = lateral
        primary_damping=(0.0, 5.0e4, 0.0),  # lateral 0 as given; x assumed 0
        secondary_stiffness=(4.8e5, 4.0e5, 4.8e5),  # x assumed = lateral
        secondary_damping=(0.0, 6.0e4, 3.0e4),  # x assumed 0
        secondary_above_bogie_cg=0.3, bogie_cg_above_axle=-0.05, **_ICE_GEOMETRY)


def default_car3d() -> Car3D:
    """The default 3D car: Zhai's high-speed passenger car (module docstring says why)."""
    return zhai_passenger()


def sks300_half_car() -> HalfCar:
    """Shinkansen SKS-300 (Wu & Yang 2003) reduced to a 4-DOF :class:`HalfCar`.

    2D reduction: the body is the whole car body (41.75 t, pitch 2080 t m^2); each "wheel" is a
    bogie with its two wheelsets lumped (3.04 + 2 x 1.78 = 6.6 t) riding rigidly on the rail;
    its suspension is the secondary stage (530 kN/m, 90.2 kN s/m), read as the value of one
    2D suspension unit (i.e. per bogie, both sides), because the 2D source model carries the
    whole body mass on two units.  The primary stage (1180 kN/m per wheelset, 4.5 times
    stiffer in series) is dropped: it changes the body bounce frequency by ~10 %; use a Car3D
    if it matters.  Half wheelbase = half the bogie-centre distance, 17.5 / 2 m.
    """
    return HalfCar(name="SKS-300 half car (secondary stage, bogies lumped)",
                   body_mass=41_750.0, body_pitch_inertia=2_080e3,
                   wheel_mass=3_040.0 + 2 * 1_780.0, stiffness=530e3, damping=90.2e3,
                   half_wheelbase=17.5 / 2)


#: EN 1991-2 Table E.4, HSLM-A: (N intermediate coaches, coach length D [m], bogie axle
#: spacing d [m], axle load P [kN]) for A1..A10
HSLM_A_TABLE = {1: (18, 18.0, 2.0, 170.0), 2: (17, 19.0, 3.5, 200.0), 3: (16, 20.0, 2.0, 180.0),
                4: (15, 21.0, 3.0, 190.0), 5: (14, 22.0, 2.0, 170.0), 6: (13, 23.0, 2.0, 180.0),
                7: (13, 24.0, 2.0, 190.0), 8: (12, 25.0, 2.5, 190.0), 9: (11, 26.0, 2.0, 210.0),
                10: (11, 27.0, 2.0, 210.0)}
#: [m] power car: bogie axle spacing and bogie-centre (pivot) distance (EN 1991-2 Fig. E.8)
HSLM_POWER_AXLE_SPACING, HSLM_POWER_PIVOTS = 3.0, 11.0
#: [m] rear axle of a power car to the first axle of the end coach (EN 1991-2 Fig. E.8)
HSLM_POWER_TO_COACH = 3.525
_KN = 1e3  # N per kN


def hslm_a(k: int) -> MovingForce:
    """HSLM-A``k`` (k = 1..10) of EN 1991-2 Annex E as moving axle loads, all equal to P.

    Approximated geometry (2N + 14 axles, symmetric): power car (axles 3 m apart in each bogie,
    pivots 11 m apart), 3.525 m to the end coach; the end coach's outer bogie and the N + 1
    articulated (Jacobs) bogies all have axle spacing d and their centres D apart, i.e. the end
    coaches are treated as having the intermediate coach length D; then the mirror image.
    EN 1991-2 Fig. E.8 dimensions the end coaches and power cars in more detail (and their axle
    loads are also P); the resonance speeds governed by D are reproduced exactly.
    """
    if k not in HSLM_A_TABLE:
        raise ValueError(f"hslm_a: `k` = {k!r}: use an integer 1..10 (HSLM-A1 .. A10)")
    n_coach, D, d, P = HSLM_A_TABLE[k]
    power = [HSLM_POWER_AXLE_SPACING, HSLM_POWER_PIVOTS - HSLM_POWER_AXLE_SPACING,
             HSLM_POWER_AXLE_SPACING]
    # bogies between the power cars: end coach outer bogie, N + 1 articulated, end coach outer
    n_bogies = n_coach + 3
    middle = []
    for b in range(n_bogies):
        middle.append(d)  # within the bogie
        if b < n_bogies - 1:
            middle.append(D - d)  # centre-to-centre D
    spacings = [*power, HSLM_POWER_TO_COACH, *middle, HSLM_POWER_TO_COACH, *power]
    n_axles = len(spacings) + 1
    return MovingForce(axle_loads=(P * _KN,) * n_axles, axle_spacings=tuple(spacings),
                       name=f"HSLM-A{k}")


VEHICLES: dict[str, Callable[[], object]] = {
    "zhai_passenger": zhai_passenger,
    "zhai_power": zhai_power,
    "ice_trailer": ice_trailer,
    "ice_power": ice_power,
    "sks300_half_car": sks300_half_car,
    **{f"hslm_a{k}": (lambda k=k: hslm_a(k)) for k in HSLM_A_TABLE},
}


def get_vehicle(name: str) -> object:
    """Build the named vehicle spec; ``name`` is a key of :data:`VEHICLES`."""
    try:
        return VEHICLES[name]()
    except KeyError:
        raise ValueError(f"get_vehicle: unknown `name` = {name!r}; known vehicles: "
                         f"{', '.join(sorted(VEHICLES))}") from None


__all__ = ["HSLM_A_TABLE", "VEHICLES", "default_car3d", "get_vehicle", "hslm_a", "ice_power",
           "ice_trailer", "sks300_half_car", "zhai_passenger", "zhai_power"]

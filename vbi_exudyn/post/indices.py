"""Safety, comfort and dimensionless indices of a vehicle-bridge run (pure numpy).

Arrays in, arrays out; no solver objects.  Contact layout and signs follow docs/conventions.md "Contact":
per wheelset two normal forces [right (+Z^t) wheel, left wheel], positive in compression, and one
tangential (lateral) resultant, positive when the rail pushes the wheel toward +Z^t.

Sources
-------
- E.G. Dimitrakopoulos, Q. Zeng, Computers & Structures 149 (2015) 43-60, Eqs. (30), (31), (33),
  (34) and Sec. 4 (limits of the Chinese high-speed railway code, the paper's ref. [53]).
- Y.B. Yang, J.D. Yau, Y.S. Wu, Vehicle-Bridge Interaction Dynamics, 2004 (impact factor, speed
  parameter; the paper's ref. [45]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vbi_exudyn.units import STANDARD_GRAVITY

__all__ = [
    "CHINA_CARBODY_LATERAL_ACC_LIMIT",
    "CHINA_CARBODY_VERTICAL_ACC_LIMIT",
    "CHINA_DERAIL_LIMIT",
    "CHINA_OFFLOAD_LIMIT",
    "G_STANDARD",
    "LimitCheck",
    "check_limits",
    "derail_factor",
    "derail_factor_with_lift",
    "dimensionless",
    "impact_factor",
    "nadal_ratio",
    "offload_factor",
    "offload_factor_with_lift",
    "speed_parameter",
]

#: Gravitational acceleration [m/s^2]: the package's one value (units.STANDARD_GRAVITY).
G_STANDARD = STANDARD_GRAVITY

#: Derail factor Q/P limit [-]; Chinese high-speed railway code, paper ref. [53], Sec. 4.1.
CHINA_DERAIL_LIMIT = 0.8

#: Offload factor dP/P limit [-]; Chinese high-speed railway code, paper ref. [53], Sec. 4.1.
CHINA_OFFLOAD_LIMIT = 0.6

#: Car-body vertical acceleration limit [m/s^2] = 0.13 g; paper ref. [53], Sec. 4.1.
CHINA_CARBODY_VERTICAL_ACC_LIMIT = 0.13 * G_STANDARD

#: Car-body lateral acceleration limit [m/s^2] = 0.10 g; paper ref. [53], Sec. 4.1.
CHINA_CARBODY_LATERAL_ACC_LIMIT = 0.10 * G_STANDARD

#: The paper takes the tangential force of one wheel as half the wheelset's resultant (Sec. 4.1).
WHEELS_PER_WHEELSET = 2


def _array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` holds non-finite values; pass finite numbers")
    return arr


def _pairs_any_sign(normal: ArrayLike) -> NDArray[np.float64]:
    """The (..., 2) normal forces [right, left] of each wheelset, any sign."""
    n = _array("normal", normal)
    if n.ndim < 1 or n.shape[-1] != WHEELS_PER_WHEELSET:
        raise ValueError(f"`normal` has shape {n.shape}; pass shape (..., 2) with the normal "
                         "forces [right (+Z^t) wheel, left wheel] of each wheelset [N]")
    return n


def _normal_pairs(normal: ArrayLike) -> NDArray[np.float64]:
    """As :func:`_pairs_any_sign`, every force compressive."""
    n = _pairs_any_sign(normal)
    if np.any(n <= 0.0):
        raise ValueError(f"`normal` has a value <= 0 (min {n.min()!r} N): a wheel has lifted "
                         "off; the derail and offload factors need compressive normal forces "
                         "> 0 [N] (derail_factor_with_lift / offload_factor_with_lift define "
                         "them where a wheel carries no load)")
    return n


def _resultants(tangential: ArrayLike, n: NDArray[np.float64]) -> NDArray[np.float64]:
    """|tangential resultant| [N] of each wheelset, shape ``n.shape[:-1]``."""
    tang = _array("tangential", tangential)
    if tang.shape != n.shape[:-1]:
        raise ValueError(f"`tangential` has shape {tang.shape}; pass one resultant per "
                         f"wheelset, shape {n.shape[:-1]} (the shape of `normal` without its "
                         "last axis)")
    return np.abs(tang)


def derail_factor(normal: ArrayLike, tangential: ArrayLike) -> NDArray[np.float64]:
    """Derail factor (Q/P) of each wheel, Eq. (33), with the paper's half-resultant rule.

    Q/P = |lambda_T| / 2 / lambda_N: the wheelset's tangential resultant is shared equally by its
    two wheels (paper Sec. 4.1, docs/conventions.md "Contact").

    Parameters
    ----------
    normal : array_like, shape (..., 2)
        Normal forces [right, left] per wheelset [N], compression positive, > 0.
    tangential : array_like, shape (...)
        Tangential (lateral) resultant per wheelset [N], either sign.

    Returns
    -------
    ndarray, shape (..., 2)
        Derail factor per wheel [-].
    """
    n = _normal_pairs(normal)
    return _resultants(tangential, n)[..., None] / WHEELS_PER_WHEELSET / n


def offload_factor(normal: ArrayLike) -> NDArray[np.float64]:
    """Offload factor of each wheelset, Eq. (34): |N_r - N_l| / (N_r + N_l).

    Parameters
    ----------
    normal : array_like, shape (..., 2)
        Normal forces [right, left] per wheelset [N], compression positive, > 0.

    Returns
    -------
    ndarray, shape (...)
        Offload factor [-], in [0, 1).
    """
    n = _normal_pairs(normal)
    return np.abs(n[..., 0] - n[..., 1]) / (n[..., 0] + n[..., 1])


def derail_factor_with_lift(normal: ArrayLike, tangential: ArrayLike) -> NDArray[np.float64]:
    """Derail factor (Q/P) of each wheel, Eq. (33), also where a wheel carries no load.

    A wheel carries load while its normal force is > 0 (elastic contact: the wheel touches;
    rigid contact: a force <= 0 is the rail holding the wheel in tension, a wheel that would
    lift).  Both wheels loaded: the paper's half-resultant rule, |lambda_T| / 2 / lambda_N, as
    :func:`derail_factor`.  One wheel unloaded: it transmits no force, so its factor is 0, and
    the loaded wheel carries the whole resultant, |lambda_T| / lambda_N.  Neither loaded (the
    wheelset in the air): nan, Q/P has no value there -- the mask is the contact state
    (``Result.contact_state``), and the lift itself is judged by the offload factor (= 1) and
    ``vbi_exudyn.post.contact``.  No numpy warning is raised.

    Parameters
    ----------
    normal : array_like, shape (..., 2)
        Normal forces [right, left] per wheelset [N], compression positive, any sign.
    tangential : array_like, shape (...)
        Tangential (lateral) resultant per wheelset [N], either sign.

    Returns
    -------
    ndarray, shape (..., 2)
        Derail factor per wheel [-]; nan where both wheels of the wheelset carry no load.
    """
    n = _pairs_any_sign(normal)
    tang = _resultants(tangential, n)
    loaded = n > 0.0
    carriers = loaded.sum(axis=-1)  # wheels of each wheelset that share the resultant
    share = np.divide(tang, carriers, out=np.full(tang.shape, np.nan), where=carriers > 0)
    q_p = np.divide(share[..., None], n, out=np.zeros(n.shape), where=loaded)
    return np.where((carriers > 0)[..., None], q_p, np.nan)


def nadal_ratio(lateral: ArrayLike, normal: ArrayLike) -> NDArray[np.float64]:
    """Nadal's ratio Y/Q of each wheel: |Y| / Q with Y the rail's lateral force on the wheel
    and Q its normal force (creep, ``Result.wheel_lateral_forces``), compared with Nadal's
    flange-climb limit (tan b - mu) / (1 + mu tan b) (``specs.creep.nadal_limit``).

    Parameters
    ----------
    lateral : array_like, shape (..., 2)
        Lateral force on each wheel [right, left] [N], either sign.
    normal : array_like, shape (..., 2)
        Normal forces [right, left] [N], compression positive.

    Returns
    -------
    ndarray, shape (..., 2)
        |Y| / Q [-]; 0 where the wheel carries no load and no lateral force, inf where it
        carries a lateral force without load (no numpy warning).
    """
    y = np.abs(_array("lateral", lateral))
    q = _pairs_any_sign(normal)
    if y.shape != q.shape:
        raise ValueError(f"nadal_ratio: `lateral` has shape {y.shape}, `normal` {q.shape}: "
                         "give both per wheel, (..., 2)")
    loaded = q > 0.0
    ratio = np.divide(y, q, out=np.where(y > 0.0, np.inf, 0.0), where=loaded)
    return ratio


def offload_factor_with_lift(normal: ArrayLike) -> NDArray[np.float64]:
    """Offload factor of each wheelset, Eq. (34), also where a wheel carries no load: the
    normal forces enter clipped at zero (a wheel holds no tension), so the factor is 1 where one
    wheel carries nothing and stays in [0, 1] by definition; 1 also where neither does (the
    wheelset has lost all its load).  No numpy warning is raised.

    Parameters
    ----------
    normal : array_like, shape (..., 2)
        Normal forces [right, left] per wheelset [N], compression positive, any sign.

    Returns
    -------
    ndarray, shape (...)
        Offload factor [-] in [0, 1].
    """
    n = np.maximum(_pairs_any_sign(normal), 0.0)
    total = n.sum(axis=-1)
    return np.divide(np.abs(n[..., 0] - n[..., 1]), total, out=np.ones(total.shape),
                     where=total > 0.0)


def impact_factor(dynamic: ArrayLike, static: ArrayLike) -> NDArray[np.float64]:
    """Impact factor I = (R_d - R_s) / R_s, Eq. (31).

    R_d and R_s are the peaks of the dynamic and the static (quasi-static) response histories
    along the last axis.  For signed histories the peak is the extreme **in the direction of the
    static response**: R_s is the static value of largest magnitude (keeping its sign), and R_d is
    the dynamic value extreme in that direction (the minimum when R_s < 0, e.g. a deflection, the
    maximum when R_s > 0).  I is then the same for a response and its negative, and equals
    R_d / R_s - 1 with both peaks taken as magnitudes when the dynamic history does not change
    sign.

    Parameters
    ----------
    dynamic : array_like, shape (..., n_t)
        Dynamic response history (any unit).
    static : array_like, shape (..., n_s) or (...)
        Static response history (same unit, any length) or its peak value.

    Returns
    -------
    ndarray, shape (...)
        Impact factor [-].
    """
    d = _array("dynamic", dynamic)
    s = _array("static", static)
    if d.ndim < 1 or d.shape[-1] == 0:
        raise ValueError(f"`dynamic` has shape {d.shape}; pass a history along the last axis")
    if s.ndim == d.ndim - 1:
        s = s[..., None]
    if s.ndim != d.ndim or s.shape[:-1] != d.shape[:-1] or s.shape[-1] == 0:
        raise ValueError(f"`static` has shape {s.shape}; pass a history with the leading shape "
                         f"{d.shape[:-1]} of `dynamic` or one peak per history")
    idx = np.argmax(np.abs(s), axis=-1)[..., None]
    r_s = np.take_along_axis(s, idx, axis=-1)[..., 0]
    if np.any(r_s == 0.0):
        raise ValueError("`static` has a zero peak; the impact factor needs a non-zero static "
                         "response (check the load and the observation point)")
    r_d = np.where(r_s > 0.0, d.max(axis=-1), d.min(axis=-1))
    return (r_d - r_s) / r_s


def speed_parameter(v: ArrayLike, omega: ArrayLike, L: ArrayLike) -> NDArray[np.float64]:
    """Dimensionless speed S = pi v / (omega L), Eq. (30).

    S is the ratio of the driving frequency pi v / L of a load crossing the span to the bridge's
    circular frequency omega; S = 1 at the first-mode resonance (Fryba's alpha).

    Parameters
    ----------
    v : array_like
        Speed [m/s], >= 0.
    omega : array_like
        Natural circular frequency [rad/s], > 0.
    L : array_like
        Span [m], > 0.

    Returns
    -------
    ndarray
        S [-], broadcast shape.
    """
    vv, om, ll = _array("v", v), _array("omega", omega), _array("L", L)
    if np.any(vv < 0.0):
        raise ValueError(f"`v` has a negative value ({vv.min()!r}); pass speeds >= 0 [m/s]")
    if np.any(om <= 0.0):
        raise ValueError(f"`omega` has a value <= 0 ({om.min()!r}); pass circular "
                         "frequencies > 0 [rad/s] (omega = 2 pi f)")
    if np.any(ll <= 0.0):
        raise ValueError(f"`L` has a value <= 0 ({ll.min()!r}); pass spans > 0 [m]")
    return np.pi * vv / (om * ll)


def dimensionless(dynamic: ArrayLike, pseudo_static: ArrayLike) -> NDArray[np.float64]:
    """Dynamic response divided by the pseudo-static response (paper Sec. 4.1).

    The pseudo-static response is the static response to the vehicle's weight (vertical) or to
    its centrifugal force -m v^2 / R (radial); it keeps its sign, so a response in its direction
    is positive.

    Parameters
    ----------
    dynamic : array_like
        Dynamic response.
    pseudo_static : array_like
        Pseudo-static response, broadcastable to ``dynamic``, non-zero.

    Returns
    -------
    ndarray
        dynamic / pseudo_static [-], broadcast shape.
    """
    d, p = _array("dynamic", dynamic), _array("pseudo_static", pseudo_static)
    if np.any(p == 0.0):
        raise ValueError("`pseudo_static` has a zero value; the dimensionless response needs a "
                         "non-zero reference (a straight bridge has no radial pseudo-static "
                         "response: report that response dimensionally)")
    return d / p


@dataclass(frozen=True, kw_only=True)
class LimitCheck:
    """Outcome of checking a history against an upper limit on its magnitude.

    Attributes
    ----------
    name : str
        What was checked (e.g. "derail factor, vehicle 1 wheelset 1").
    limit : float
        Allowed maximum of |value| (same unit as the values).
    worst : float
        Value of largest magnitude (with its sign).
    index_of_worst : tuple of int
        Index of ``worst`` in the checked array.
    time_of_worst : float or None
        Time [s] of ``worst`` when times were given (along the first axis), else None.
    passed : bool
        |worst| <= limit.
    """

    name: str
    limit: float
    worst: float
    index_of_worst: tuple[int, ...]
    time_of_worst: float | None
    passed: bool


def check_limits(values: ArrayLike, limit: float, name: str,
                 times: ArrayLike | None = None) -> LimitCheck:
    """Check that |values| stays within ``limit``; report the worst entry.

    Parameters
    ----------
    values : array_like, shape (n_t, ...)
        History of an index (time along the first axis when ``times`` is given).
    limit : float
        Allowed maximum of |value|, > 0 (e.g. :data:`CHINA_DERAIL_LIMIT`).
    name : str
        Label of the check.
    times : array_like, shape (n_t,), optional
        Times [s] of the first axis of ``values``.

    Returns
    -------
    LimitCheck
    """
    vals = _array("values", values)
    if vals.size == 0:
        raise ValueError("`values` is empty; pass at least one value to check")
    lim = float(limit)
    if not np.isfinite(lim) or lim <= 0.0:
        raise ValueError(f"`limit` = {limit!r}: pass a finite limit > 0 on |value|")
    flat = int(np.argmax(np.abs(vals)))
    index = tuple(int(i) for i in np.unravel_index(flat, vals.shape))
    worst = float(vals.reshape(-1)[flat])
    t_worst: float | None = None
    if times is not None:
        tt = _array("times", times)
        n_first = vals.shape[0] if vals.ndim else 0
        if vals.ndim == 0 or tt.shape != (n_first,):
            raise ValueError(f"`times` has shape {tt.shape}; pass one time per entry of the "
                             f"first axis of `values`, shape ({n_first},)")
        t_worst = float(tt[index[0]])
    return LimitCheck(name=name, limit=lim, worst=worst, index_of_worst=index,
                      time_of_worst=t_worst, passed=bool(abs(worst) <= lim))

"""Time scales and Earth rotation.

A scenario's epoch is UTC. Julian dates are kept as two-part pairs (erfa convention). UT1-UTC
and polar motion come from the IERS tables shipped in ``astropy-iers-data`` (finals2000A, IERS
Bulletin A, daily, linearly interpolated); nothing is downloaded.

Earth rotation GCRS -> ITRS is the IAU 2006/2000A celestial-to-terrestrial matrix of erfa
(``c2t06a``: precession-nutation, Earth rotation angle, polar motion).
"""

from dataclasses import dataclass
from datetime import UTC, datetime
from functools import lru_cache

import erfa
import numpy as np

from adcskit.constants import SECONDS_PER_DAY
from adcskit.scenario.common import parse_epoch  # noqa: F401  (the epoch's one parser)


class TimeRangeError(ValueError):
    """A date outside the tables a model needs."""


@lru_cache(maxsize=1)
def _iers_table():
    """(mjd, ut1_utc_s, xp_rad, yp_rad) from finals2000A.all (Bulletin A columns)."""
    from astropy_iers_data import IERS_A_FILE

    mjd, dut, xp, yp = [], [], [], []
    with open(IERS_A_FILE) as f:
        for line in f:
            if len(line) < 68 or not line[58:68].strip() or not line[18:27].strip():
                continue
            mjd.append(float(line[7:15]))
            xp.append(float(line[18:27]))
            yp.append(float(line[37:46]))
            dut.append(float(line[58:68]))
    arcsec = np.pi / 180.0 / 3600.0
    mjd = np.array(mjd)
    # UT1-UTC jumps by 1 s at leap seconds: keep UT1-TAI, which is continuous, for interpolation.
    ut1_tai = np.array(dut) - _tai_minus_utc(mjd)
    return mjd, ut1_tai, np.array(xp) * arcsec, np.array(yp) * arcsec


def _tai_minus_utc(mjd_utc):
    """TAI-UTC [s] at UTC MJDs (erfa.dat, vectorised)."""
    y, m, d, fd = erfa.jd2cal(2400000.5, np.asarray(mjd_utc, dtype=float))
    return erfa.dat(y, m, d, fd)


def earth_orientation(mjd_utc):
    """UT1-UTC [s] and polar motion x_p, y_p [rad] at UTC MJDs (linear interpolation).

    Dates beyond the last predicted row raise ``TimeRangeError``: the table is not extrapolated.
    """
    mjd, ut1_tai, xp, yp = _iers_table()
    mjd_utc = np.asarray(mjd_utc, dtype=float)
    if np.any(mjd_utc < mjd[0]) or np.any(mjd_utc > mjd[-1]):
        raise TimeRangeError(
            f"epoch MJD {float(np.min(mjd_utc)):.3f}..{float(np.max(mjd_utc)):.3f} is outside the "
            f"IERS table {mjd[0]:.0f}..{mjd[-1]:.0f} (astropy-iers-data); expected a date inside it"
        )
    ut1_utc = np.interp(mjd_utc, mjd, ut1_tai) + _tai_minus_utc(mjd_utc)
    return ut1_utc, np.interp(mjd_utc, mjd, xp), np.interp(mjd_utc, mjd, yp)


@dataclass(frozen=True)
class TimeScales:
    """Two-part Julian dates of one grid of instants in UTC, TT and UT1."""

    jd_utc: tuple[np.ndarray, np.ndarray]
    jd_tt: tuple[np.ndarray, np.ndarray]
    jd_ut1: tuple[np.ndarray, np.ndarray]
    xp_rad: np.ndarray
    yp_rad: np.ndarray

    @property
    def mjd_utc(self):
        return (self.jd_utc[0] - 2400000.5) + self.jd_utc[1]


def utc_jd(epoch: datetime):
    """Two-part UTC Julian date of an aware datetime (erfa.dtf2d, leap-second aware)."""
    e = epoch.astimezone(UTC)
    sec = e.second + e.microsecond * 1e-6
    return erfa.dtf2d("UTC", e.year, e.month, e.day, e.hour, e.minute, sec)


def time_scales(epoch: datetime, t_s: np.ndarray) -> TimeScales:
    """UTC, TT and UT1 Julian dates at ``epoch + t_s`` (t_s elapsed SI seconds)."""
    t_s = np.asarray(t_s, dtype=float)
    j1, j2 = utc_jd(epoch)
    # Step in TAI (uniform SI seconds), then convert back to UTC across any leap second.
    a1, a2 = erfa.utctai(j1, j2)
    tai = (np.full_like(t_s, a1), a2 + t_s / SECONDS_PER_DAY)
    utc = erfa.taiutc(*tai)
    tt = erfa.taitt(*tai)
    mjd_utc = (utc[0] - 2400000.5) + utc[1]
    dut1, xp, yp = earth_orientation(mjd_utc)
    ut1 = erfa.utcut1(utc[0], utc[1], dut1)
    return TimeScales(jd_utc=utc, jd_tt=tt, jd_ut1=ut1, xp_rad=xp, yp_rad=yp)


def gcrs_to_itrs_matrix(ts: TimeScales) -> np.ndarray:
    """(N, 3, 3) matrices R with r_itrs = R r_gcrs (IAU 2006/2000A, erfa.c2t06a)."""
    return erfa.c2t06a(ts.jd_tt[0], ts.jd_tt[1], ts.jd_ut1[0], ts.jd_ut1[1], ts.xp_rad, ts.yp_rad)


def earth_rotation_angle(ts: TimeScales) -> np.ndarray:
    """ERA [rad] (IAU 2000, erfa.era00)."""
    return erfa.era00(*ts.jd_ut1)


def gmst82(ts: TimeScales) -> np.ndarray:
    """Greenwich mean sidereal time, IAU 1982 model [rad], used at the TEME boundary."""
    return erfa.gmst82(*ts.jd_ut1)

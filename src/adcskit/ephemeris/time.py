"""Time scales and Earth rotation.

A scenario's epoch is UTC. Julian dates are kept as two-part pairs (erfa convention). UT1-UTC
and polar motion come from the IERS tables shipped in ``astropy-iers-data`` (finals2000A, IERS
Bulletin A, daily, linearly interpolated); nothing is downloaded.

Earth rotation GCRS -> ITRS is the IAU 2006/2000A celestial-to-terrestrial matrix of erfa
(``c2t06a``: precession-nutation, Earth rotation angle, polar motion).

Past the table's last row (its Bulletin A prediction ends about one year after the data's
release) the Earth orientation is extrapolated, as the IERS itself predicts it: UT1-TAI is
continued along its mean rate over the table's last year (the linear term of the Bulletin A
prediction UT1-UTC = a + b (MJD - MJD0), IERS Bulletin A, "Predictions"; the seasonal terms
average out over that year) and polar motion is held at its last value. Before the table's
first row (1973) both are held at their first values. Attitude work hardly notices: cut the
table at past dates and this rule predicts UT1-UTC two years on within 0.35 s (5 arcsec of
Earth rotation) and polar motion within 0.25 arcsec (tests/ephemeris/test_earth_orientation).
Dates before 1960, where UTC itself is undefined, are refused. An extrapolated date emits one
``EarthOrientationExtrapolated`` warning.
"""

import warnings
from dataclasses import dataclass
from datetime import UTC, datetime
from functools import lru_cache

import erfa
import numpy as np

from adcskit.constants import SECONDS_PER_DAY
from adcskit.scenario.common import (  # noqa: F401  (the epoch's one parser and its error)
    FIRST_UTC_YEAR,
    TimeRangeError,
    parse_epoch,
)


class EarthOrientationExtrapolated(UserWarning):
    """Some dates lie outside the IERS table: UT1-UTC and polar motion were extrapolated."""


_WARNED: set = set()  # one warning per process

DAYS_PER_YEAR = 365.25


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
    """TAI-UTC [s] at UTC MJDs (erfa.dat, vectorised). erfa flags years more than five past
    its release as dubious (a leap second may come); its last value is the best there is."""
    y, m, d, fd = erfa.jd2cal(2400000.5, np.asarray(mjd_utc, dtype=float))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", erfa.ErfaWarning)
        return erfa.dat(y, m, d, fd)


def iers_range_mjd():
    """(first, last) UTC MJD of the IERS table."""
    mjd = _iers_table()[0]
    return float(mjd[0]), float(mjd[-1])


def mjd_to_utc_text(mjd_utc: float) -> str:
    """'YYYY-MM-DD' of a UTC MJD, for messages."""
    y, m, d, _ = erfa.jd2cal(2400000.5, float(mjd_utc))
    return f"{int(y):04d}-{int(m):02d}-{int(d):02d}"


def extrapolated_orientation(mjd, ut1_tai, xp, yp, mjd_utc):
    """(UT1-TAI, x_p, y_p) at ``mjd_utc`` from a table (mjd, ut1_tai, xp, yp): interpolated
    linearly inside it; past its end UT1-TAI continues from the last row along the table's mean
    rate over its last year (the linear Bulletin A prediction) and x_p, y_p are held; before
    its start all three are held at the first row."""
    mjd_utc = np.asarray(mjd_utc, dtype=float)
    last_year = mjd >= mjd[-1] - DAYS_PER_YEAR
    rate_s_per_day = np.polyfit(mjd[last_year], ut1_tai[last_year], 1)[0]
    ut1 = np.interp(mjd_utc, mjd, ut1_tai)
    ut1 = np.where(mjd_utc > mjd[-1], ut1_tai[-1] + rate_s_per_day * (mjd_utc - mjd[-1]), ut1)
    return ut1, np.interp(mjd_utc, mjd, xp), np.interp(mjd_utc, mjd, yp)


def earth_orientation(mjd_utc):
    """UT1-UTC [s] and polar motion x_p, y_p [rad] at UTC MJDs: the IERS table interpolated
    linearly, extrapolated outside it (see the module's notes; one warning says so)."""
    mjd, ut1_tai, xp, yp = _iers_table()
    mjd_utc = np.asarray(mjd_utc, dtype=float)
    if (np.any(mjd_utc < mjd[0]) or np.any(mjd_utc > mjd[-1])) and not _WARNED:
        _WARNED.add(True)
        warnings.warn(EarthOrientationExtrapolated(extrapolation_note()), stacklevel=2)
    ut1_tai_s, x_p, y_p = extrapolated_orientation(mjd, ut1_tai, xp, yp, mjd_utc)
    return ut1_tai_s + _tai_minus_utc(mjd_utc), x_p, y_p


def extrapolation_note() -> str:
    """The one-line statement of what outside the IERS table means (warning, results attrs)."""
    first, last = iers_range_mjd()
    return (f"epoch_utc: dates outside the IERS table ({mjd_to_utc_text(first)} to "
            f"{mjd_to_utc_text(last)} UTC, astropy-iers-data) use extrapolated Earth "
            "orientation: UT1-UTC along its last-year rate, polar motion held (an error of "
            "about 5 arcsec of Earth rotation two years past the table)")


def orientation_extrapolated(epoch_utc: str, duration_s: float) -> bool:
    """Whether any instant of [epoch, epoch + duration] lies outside the IERS table."""
    first, last = iers_range_mjd()
    j1, j2 = utc_jd(parse_epoch(epoch_utc))
    start = (j1 - 2400000.5) + j2
    return bool(start < first or start + duration_s / SECONDS_PER_DAY > last)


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
    with warnings.catch_warnings():  # "dubious year": see _tai_minus_utc
        warnings.simplefilter("ignore", erfa.ErfaWarning)
        return erfa.dtf2d("UTC", e.year, e.month, e.day, e.hour, e.minute, sec)


def time_scales(epoch: datetime, t_s: np.ndarray) -> TimeScales:
    """UTC, TT and UT1 Julian dates at ``epoch + t_s`` (t_s elapsed SI seconds)."""
    t_s = np.asarray(t_s, dtype=float)
    j1, j2 = utc_jd(epoch)
    # Step in TAI (uniform SI seconds), then convert back to UTC across any leap second.
    with warnings.catch_warnings():  # "dubious year": see _tai_minus_utc
        warnings.simplefilter("ignore", erfa.ErfaWarning)
        a1, a2 = erfa.utctai(j1, j2)
        tai = (np.full_like(t_s, a1), a2 + t_s / SECONDS_PER_DAY)
        utc = erfa.taiutc(*tai)
    tt = erfa.taitt(*tai)
    mjd_utc = (utc[0] - 2400000.5) + utc[1]
    dut1, xp, yp = earth_orientation(mjd_utc)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", erfa.ErfaWarning)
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

"""Two-line element sets at the scenario boundary: format, checksums, and the ``sgp4``
package's own parse (Vallado et al. 2006, 'Revisiting Spacetrack Report #3'; the TLE format of
CelesTrak's documentation: 69 ASCII characters a line, a modulo-10 checksum in column 69)."""

from adcskit.scenario.common import FIRST_UTC_YEAR


class TLEError(ValueError):
    """A two-line element set that cannot be parsed."""


def tle_checksum(line: str) -> int:
    return sum(int(c) if c.isdigit() else (1 if c == "-" else 0) for c in line[:68]) % 10


def check_tle_line(line: str, k: int) -> str:
    """Line k (1 or 2) of a TLE: 69 ASCII characters, its line number, a valid modulo-10
    checksum, and elements that describe an orbit (epoch from 1960, inclination 0..180 deg,
    positive mean motion)."""
    bad = next((i for i, c in enumerate(line) if not c.isascii()), None)
    if bad is not None:  # int() and float() would read a fullwidth or Arabic-Indic digit
        raise TLEError(f"character {line[bad]!r} in column {bad + 1} is not ASCII; expected "
                       "the TLE's ASCII digits, letters and signs")
    if len(line) != 69 or line[:2] != f"{k} ":
        raise TLEError(f"{len(line)} characters; expected 69 characters starting with '{k} '")
    if not line[68].isdigit() or int(line[68]) != tle_checksum(line):
        raise TLEError(f"checksum {line[68]!r} does not match; expected {tle_checksum(line)}")
    if k == 1:
        year = int(_number(line, 19, 20, "epoch year"))
        year += 1900 if year >= 57 else 2000  # the TLE's two-digit years: 1957-2056
        if year < FIRST_UTC_YEAR:
            raise TLEError(f"epoch year {year} (columns 19-20) is before "
                           f"{FIRST_UTC_YEAR}-01-01, where UTC is undefined; expected an epoch "
                           f"from {FIRST_UTC_YEAR} on")
    else:
        inclination = _number(line, 9, 16, "inclination [deg]")
        if not 0 <= inclination <= 180:
            raise TLEError(f"inclination {inclination:g} deg (columns 9-16); expected 0 to "
                           "180 deg")
        if _number(line, 53, 63, "mean motion [rev/day]") <= 0:
            raise TLEError(f"mean motion {line[52:63].strip()!r} rev/day (columns 53-63); "
                           "expected a positive number of revolutions per day")
    return line


def _number(line: str, first: int, last: int, what: str) -> float:
    """The number in columns ``first`` to ``last`` (from 1, inclusive) of a TLE line."""
    text = line[first - 1:last]
    try:
        return float(text)
    except ValueError:
        raise TLEError(f"columns {first}-{last} {text!r}: expected the {what} as a "
                       "number") from None


def parse_tle(line1: str, line2: str):
    """Satrec of a TLE, checking line numbers, length, checksums and satellite numbers."""
    from sgp4.api import WGS72, Satrec

    for k, line in ((1, line1), (2, line2)):
        try:
            check_tle_line(line, k)
        except TLEError as exc:
            raise TLEError(f"line {k} {line!r}: {exc}") from None
    if line1[2:7] != line2[2:7]:
        raise TLEError(f"satellite numbers differ: {line1[2:7]!r} vs {line2[2:7]!r}")
    try:
        sat = Satrec.twoline2rv(line1, line2, WGS72)
    except Exception as exc:  # sgp4 raises ValueError with its own words
        raise TLEError(f"sgp4 cannot parse the TLE: {exc}") from None
    return sat


def require_tle(table, where: str):
    """The Satrec of ``table.tle_line1/2``, or an error naming ``where`` when a line is missing."""
    if table.tle_line1 is None or table.tle_line2 is None:
        raise ValueError(f"{where} needs tle_line1 and tle_line2")
    return parse_tle(table.tle_line1, table.tle_line2)

"""Two-line element sets at the scenario boundary: format, checksums, and the ``sgp4``
package's own parse (Vallado et al. 2006, 'Revisiting Spacetrack Report #3'; the TLE format of
CelesTrak's documentation: 69 characters a line, a modulo-10 checksum in column 69)."""


class TLEError(ValueError):
    """A two-line element set that cannot be parsed."""


def tle_checksum(line: str) -> int:
    return sum(int(c) if c.isdigit() else (1 if c == "-" else 0) for c in line[:68]) % 10


def check_tle_line(line: str, k: int) -> str:
    """Line k (1 or 2) of a TLE: 69 characters, its line number, a valid modulo-10 checksum."""
    if len(line) != 69 or line[:2] != f"{k} ":
        raise TLEError(f"{len(line)} characters; expected 69 characters starting with '{k} '")
    if not line[68].isdigit() or int(line[68]) != tle_checksum(line):
        raise TLEError(f"checksum {line[68]!r} does not match; expected {tle_checksum(line)}")
    return line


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

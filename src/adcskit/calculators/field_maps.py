"""World maps of the geomagnetic main field at one altitude (Gießelmann 2006, §3.3, Figs. 3.4-3.7:
IGRF, degree and order 13, 700 km above R_E = 6378.135 km, 2006-04-01).

The field is adcskit's own IGRF evaluator (``adcskit.ephemeris.igrf``, eq. 3.11-3.13) on a
geocentric sphere; its components become the geophysicists' X (north), Y (east) and Z (down)
and the total intensity F (eq. 3.14):

    X = -B_theta,  Y = B_phi,  Z = -B_r,  H = sqrt(X^2 + Y^2),  F = sqrt(H^2 + Z^2)

in Gauss (1 G = 1e5 nT). The thesis used IGRF-10 (its 2005 coefficients provisional);
adcskit ships IGRF-14, whose definitive 2005 field differs by tens of nT.
"""

import math

import erfa
import numpy as np

from adcskit.ephemeris.igrf import igrf_spherical

GAUSS = 1e-4  # T
COMPONENTS = {"total": "total flux density F", "down": "downward flux density Z",
              "east": "eastward flux density Y", "north": "northward flux density X"}
FIGURES = {"total": "3.4", "down": "3.5", "east": "3.6", "north": "3.7"}


def julian_date(date_iso):
    """JD at 0 h UTC of a YYYY-MM-DD date; ValueError naming the date if it is not one."""
    try:
        y, m, d = (int(x) for x in date_iso.split("-"))
        return float(sum(erfa.cal2jd(y, m, d)))
    except Exception as exc:
        raise ValueError(f"date {date_iso!r}: expected YYYY-MM-DD") from exc


def field_maps(altitude_km=700.0, date="2006-04-01", max_degree=13, step_deg=1.0,
               r_earth_m=6378.135e3):
    """F, Z, Y, X [G] on a latitude x longitude grid (latitudes strictly inside +-90 deg,
    where B_phi's 1 / sin(theta) is defined), with their extremes and where they occur."""
    lat = np.arange(-90 + step_deg / 2, 90, step_deg)
    lon = np.arange(-180, 180 + step_deg / 2, step_deg)
    LON, LAT = np.meshgrid(lon, lat)
    theta, phi = np.radians(90 - LAT), np.radians(LON)
    b_r, b_t, b_p = igrf_spherical(r_earth_m + 1e3 * altitude_km, theta, phi,
                                   julian_date(date), max_degree)
    maps = {"north": -b_t / GAUSS, "east": b_p / GAUSS, "down": -b_r / GAUSS}
    maps["total"] = np.sqrt(maps["north"]**2 + maps["east"]**2 + maps["down"]**2)
    extremes = {}
    for name, grid in maps.items():
        k_max, k_min = np.unravel_index(np.argmax(grid), grid.shape), np.unravel_index(
            np.argmin(grid), grid.shape)
        extremes[name] = {"max_g": float(grid[k_max]), "max_lat_lon_deg": [
            float(lat[k_max[0]]), float(lon[k_max[1]])], "min_g": float(grid[k_min]),
            "min_lat_lon_deg": [float(lat[k_min[0]]), float(lon[k_min[1]])]}
    return {"latitude_deg": lat, "longitude_deg": lon, "maps_g": maps, "extremes": extremes,
            "altitude_km": altitude_km, "date": date, "max_degree": max_degree}


def plot_field_maps(result, directory):
    """One contour plot per component, named like the thesis's figures; returns the paths."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    lon, lat = result["longitude_deg"], result["latitude_deg"]
    paths = []
    for name, grid in result["maps_g"].items():
        step = 0.05  # G between contours
        lo, hi = math.floor(grid.min() / step) * step, math.ceil(grid.max() / step) * step
        levels = np.arange(lo, hi + step / 2, step)
        fig, ax = plt.subplots(figsize=(10, 5.2), constrained_layout=True)
        filled = ax.contourf(lon, lat, grid, levels=levels, cmap="viridis")
        lines = ax.contour(lon, lat, grid, levels=levels, colors="k", linewidths=0.5)
        ax.clabel(lines, fmt=lambda v: f"{v + 0.0:.2f}".replace("-0.00", "0.00"), fontsize=7)
        fig.colorbar(filled, ax=ax, label=f"{name} [G]", shrink=0.9)
        ax.set_xlabel("east longitude [deg]")
        ax.set_ylabel("geocentric latitude [deg]")
        ax.set_xticks(range(-180, 181, 30))
        ax.set_yticks(range(-90, 91, 30))
        ax.set_title(f"IGRF degree {result['max_degree']}, {result['altitude_km']:g} km, "
                     f"{result['date']}: {COMPONENTS[name]} "
                     f"(Giesselmann Fig. {FIGURES[name]})")
        path = directory / f"field-{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(str(path))
    return paths


__all__ = ["field_maps", "julian_date", "plot_field_maps"]

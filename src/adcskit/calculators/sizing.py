"""Sizing and budget formulas of the two documents.

- ``bdot_gain``: |C| <= m_max / (|w| B_max) (Gießelmann 2006, eq. 7.3) and
  k_w = 2 n (1 + sin xi) I_min (Pareschi et al. 2024, eq. 36).
- ``disturbance_budget``: worst-case torques (Gießelmann 2006, §3.2): drag
  1/2 rho c_D A_p v^2 (c_CP - c_CG) with A_p = a^2/2 (1 + sqrt 6) (eq. 3.1-3.2), solar pressure
  S/c A_p (1 + r) cos i (c_CP - c_CG) (eq. 3.4), residual dipole D 2M/R^3 (eq. 3.8).
- ``sun_coverage``: the FOV for gapless coverage acot(sqrt 2) (eq. 4.50-4.52), the uncovered
  fraction of five heads (eq. 4.53-4.60) and the apparent Earth radius asin(R_E/(R_E + h))
  (eq. 4.61-4.62).
- ``dipole_field``: B0, dipole co-elevation and longitude (eq. 3.16-3.18) and the inclination
  of the magnetic equator, from the IGRF coefficients at a date.
"""

import math

from adcskit.constants import MU_EARTH, R_EARTH_WGS72


def box_max_projected_area_m2(sides_m) -> float:
    """Largest shadow of a box a x b x c: |n_x| bc + |n_y| ca + |n_z| ab is largest along
    n ~ (bc, ca, ab), sqrt((bc)^2 + (ca)^2 + (ab)^2) (sqrt 3 a^2 for a cube)."""
    a, b, c = sides_m
    return math.sqrt((b * c) ** 2 + (c * a) ** 2 + (a * b) ** 2)


TABLE_3_5_DENSITY_KG_M3 = 6.2e-12  # Gießelmann §3.2: 600 km, high solar activity


def disturbance_budget(side_m=0.1, altitude_km=600.0, density_kg_m3=None, cd=2.2,
                       cp_cg_offset_m=0.02, solar_flux_w_m2=1428.0, reflectance=0.6,
                       incidence_deg=0.0, residual_dipole_am2=0.01, dipole_moment_t_m3=7.79e15,
                       r_earth_m=R_EARTH_WGS72, speed_of_light=3e8, projected_area_m2=None):
    """Worst-case torques [N m]; defaults are Gießelmann's §3.2 assumptions (600 km, 2 cm
    CP-CG, the perihelion flux 1428 W/m^2 of Table 3.4) but the density: none given, that of
    the runs' exponential table (Vallado 2013, Table 8-4) at ``altitude_km``; Table 3.5's is
    ``TABLE_3_5_DENSITY_KG_M3`` (high solar activity). ``projected_area_m2`` replaces the
    cube's A_p (eq. 3.2) for other shapes."""
    if density_kg_m3 is None:
        from adcskit.ephemeris.atmosphere import tabulated_exponential_density

        density_kg_m3 = float(tabulated_exponential_density(altitude_km * 1e3))
    area = side_m**2 / 2 * (1 + math.sqrt(6)) if projected_area_m2 is None else \
        projected_area_m2
    r = r_earth_m + altitude_km * 1e3
    v = math.sqrt(MU_EARTH / r)
    drag = 0.5 * density_kg_m3 * cd * area * v**2 * cp_cg_offset_m
    srp = solar_flux_w_m2 / speed_of_light * area * (1 + reflectance) * math.cos(
        math.radians(incidence_deg)) * cp_cg_offset_m
    dipole = residual_dipole_am2 * 2 * dipole_moment_t_m3 / r**3
    return {"projected_area_m2": area, "velocity_m_s": v, "density_kg_m3": density_kg_m3,
            "drag_nm": drag, "srp_nm": srp,
            "dipole_nm": dipole, "total_nm": drag + srp + dipole}


def spherical_cap_sr(radius_rad):
    """S_cap = 2 pi (1 - cos beta)  (eq. 4.59)."""
    return 2 * math.pi * (1 - math.cos(radius_rad))


def cap_overlap_sr(rho, eps, alpha):
    """Overlap of two small circles of radii rho, eps at centre distance alpha (eq. 4.60)."""
    return (2 * math.pi
            - 2 * math.cos(rho) * math.acos((math.cos(eps) - math.cos(rho) * math.cos(alpha))
                                            / (math.sin(rho) * math.sin(alpha)))
            - 2 * math.cos(eps) * math.acos((math.cos(rho) - math.cos(eps) * math.cos(alpha))
                                            / (math.sin(eps) * math.sin(alpha)))
            - 2 * math.acos((math.cos(alpha) - math.cos(eps) * math.cos(rho))
                            / (math.sin(eps) * math.sin(rho))))


def sun_coverage(fov_half_deg=60.0, altitude_km=800.0, r_earth_m=R_EARTH_WGS72):
    """Five face heads (no head on the nadir face): S_x = 2 (pi - S_cap + S_OL) (eq. 4.55)."""
    beta = math.radians(fov_half_deg)
    s_x = 2 * (math.pi - spherical_cap_sr(beta) + cap_overlap_sr(beta, beta, math.pi / 2))
    alpha = math.asin(r_earth_m / (r_earth_m + altitude_km * 1e3))
    # cot(gamma) = cos(Gamma), Gamma = 45 deg (eq. 4.51); eq. 4.52 prints "arccot sqrt 2"
    # but its value, 54.73 deg, is arccot(1/sqrt 2) = atan(sqrt 2)
    return {"fov_gapless_deg": math.degrees(math.atan(1 / math.cos(math.pi / 4))),
            "uncovered_sr": s_x, "uncovered_fraction": s_x / (4 * math.pi),
            "earth_radius_deg": math.degrees(alpha), "earth_sr": spherical_cap_sr(alpha)}


def dipole_field(jd, r_earth_m=R_EARTH_WGS72):
    from adcskit.ephemeris.igrf import dipole_parameters

    b0, theta, phi = (float(x[0]) for x in dipole_parameters(jd))
    return {"b0_nt": b0 * 1e9, "dipole_moment_nt_m3": b0 * 1e9 * r_earth_m**3,
            "coelevation_deg": math.degrees(theta), "east_longitude_deg": math.degrees(phi),
            "magnetic_equator_inclination_deg": 180.0 - math.degrees(theta)}


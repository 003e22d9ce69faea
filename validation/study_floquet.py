"""floquet-7.8 and floquet-7.9 (Gießelmann 2006, §7.3.1 and §7.3.4): the characteristic
multipliers of the linear periodic closed loop x' = (F - G(t) K) x over one orbit. adcskit
reproduces the gain of eq. 7.8 to 0.14 % but not the printed multipliers: with the printed
gain of eq. 7.9 the dominant pair is -0.292 +- 0.054i against -0.2552 +- 0.136i, of nearly
the same magnitude (0.297 against 0.289) but turned by 10 deg.

For eq. 7.9 the gain is printed, so the pair depends only on F and G(t). Swept here:

- G(t), the field of eq. 5.24 in the orbit frame: the sign of each component (a component
  taken in the other sense of its axis; a global sign drops out of B B^T); the inclination
  to the magnetic equator (98.18 - 10.26, 98.18, 98.18 + 10.26 deg); the radius (a of
  Table 7.1 or R_E + 700 km); B0 (IGRF-10 or IGRF-14); the real IGRF field along the
  orbit, over the orbit from the epoch and from later starts through the day;
- F: the physical signs of eq. 2.36/2.40, eq. 2.70 as printed, or each of its three printed
  signs alone (pitch stiffness +3 sigma_2, yaw stiffness +sigma_3, coupling -w0 (1 + sigma_3));
- the monodromy's integration: 1000, 4000 (adcskit) or 16000 RK4 steps; the period of the
  semi-major axis or the 5920.8 s of Table 7.1;
- the gain's frame: K on (dq, dq') or on (dq, w_bo) (w = 2 dq' for small angles: the right
  block times 2 or 1/2);
- for eq. 7.8 also G_avg, the average the ARE sees: eq. 5.42 or the IGRF day average.

Run: ``python validation/study_floquet.py`` (about 2 minutes).
"""

import math

import _study
import numpy as np

NAME = "floquet"
PRINTED_ENTRIES = ((4, 1), (5, 2), (5, 3))  # where eq. 2.70 as printed differs from F
PUBLISHED = {"7.8": 0.0549 + 0.0407j, "7.9": -0.2552 + 0.136j}


def case(**kw) -> dict:
    from adcskit.calculators.presets import PRESETS

    c = PRESETS["compass1"]
    base = {"I": c.orbit_inertia, "radius_m": c.semi_major_axis_m,
            "incl_rad": c.incl_mag_rad, "b0_t": c.b0_t, "signs": (1, 1, 1),
            "printed": (0, 0, 0),
            "steps": 4000, "period_s": None, "rate_scale": 1.0, "field": None,
            "g_avg": None}
    return {**base, **kw}


def multipliers_of(gains: str, p: dict) -> tuple[np.ndarray, np.ndarray]:
    import jax.numpy as jnp

    from adcskit.constants import R_EARTH_WGS72
    from adcskit.fsw.control import K_LQR_REDUCED_YAW
    from adcskit.synthesis import lqr
    from adcskit.synthesis.floquet import multipliers

    w0 = math.sqrt(3.986004418e14 / p["radius_m"] ** 3)
    F = lqr.plant_matrix(p["I"], w0)
    for use, entry in zip(p["printed"], PRINTED_ENTRIES, strict=True):
        if use:
            F[entry] = lqr.plant_matrix(p["I"], w0, printed=True)[entry]
    if gains == "7.9":
        K = np.asarray(K_LQR_REDUCED_YAW, float)
    else:
        G_avg = p["g_avg"] if p["g_avg"] is not None else lqr.averaged_control_input_analytic(
            p["I"], p["radius_m"], p["incl_rad"], p["b0_t"])
        K, _ = lqr.lqr_gain(F, G_avg, lqr.weighting_matrix(20000.0))
    K = np.asarray(K) * np.r_[np.ones(3), np.full(3, p["rate_scale"])]
    period = p["period_s"] or 2 * math.pi / w0
    k = p["b0_t"] * (R_EARTH_WGS72 / p["radius_m"]) ** 3
    s1, s2, s3 = p["signs"]
    Ij = jnp.asarray(p["I"])
    if p["field"] is None:  # the dipole of eq. 5.24
        def b_of_t(t):
            return jnp.stack([s1 * k * jnp.cos(w0 * t) * math.sin(p["incl_rad"]),
                              -s2 * k * math.cos(p["incl_rad"]) + 0 * t,
                              2 * s3 * k * jnp.sin(w0 * t) * math.sin(p["incl_rad"])])
    else:  # samples (t, B) of the IGRF field along the orbit
        t_s, b_s = (jnp.asarray(x) for x in p["field"])

        def b_of_t(t):
            return jnp.stack([jnp.interp(t, t_s, b_s[:, i]) for i in range(3)])

    def G_of_t(t):
        b = b_of_t(t)
        outer = jnp.outer(b, b) - jnp.dot(b, b) * jnp.eye(3)
        return jnp.concatenate([jnp.zeros((3, 3)), 0.5 * outer / Ij[:, None]], 0)

    return multipliers(lqr.periodic_monodromy(F, K, G_of_t, period, p["steps"])), K


def igrf_orbit(start_orbits: float, period_s: float):
    """The IGRF field along the truth orbit of compass1-lqr-ideal for one orbit from
    ``start_orbits`` after the epoch, time measured from that start."""
    from adcskit.synthesis.lqr import orbit_frame_field

    t, b = orbit_frame_field("compass1-lqr-ideal", (start_orbits + 1.05) * period_s, 5.0)
    keep = t >= start_orbits * period_s - 5.0
    return t[keep] - start_orbits * period_s, b[keep]


def variants() -> list[tuple[str, str, dict]]:
    from adcskit.constants import R_EARTH_WGS72
    from adcskit.synthesis.lqr import averaged_control_input_igrf

    c = case()
    period = 2 * math.pi / math.sqrt(3.986004418e14 / c["radius_m"] ** 3)
    incl = math.radians(98.182)
    out = [("adcskit (eq. 5.24 dipole)", "the row", case())]
    out += [(f"sign of B_{i + 1} reversed", "G(t) sign", case(signs=tuple(
        -1 if j == i else 1 for j in range(3)))) for i in range(3)]
    out += [("i = 98.18 deg (orbit)", "G(t) inclination", case(incl_rad=incl)),
            ("i = 98.18 + 10.26 deg", "G(t) inclination",
             case(incl_rad=math.radians(98.182 + 10.26))),
            ("r = R_E + 700 km", "G(t) radius", case(radius_m=R_EARTH_WGS72 + 700e3)),
            ("B0 IGRF-14 30034.11 nT", "G(t) field model", case(b0_t=30034.11e-9)),
            ("F as printed (eq. 2.70)", "plant", case(printed=(1, 1, 1))),
            ("F with +3 sigma_2 (pitch) printed", "plant", case(printed=(1, 0, 0))),
            ("F with +sigma_3 (yaw) printed", "plant", case(printed=(0, 1, 0))),
            ("F with -w0 (1 + sigma_3) printed", "plant", case(printed=(0, 0, 1))),
            ("1000 RK4 steps", "integration", case(steps=1000)),
            ("16000 RK4 steps", "integration", case(steps=16000)),
            ("period 5920.8 s (Table 7.1)", "integration", case(period_s=5920.8)),
            ("K on (dq, w): rate block x 2", "gain frame", case(rate_scale=2.0)),
            ("K on (dq, w): rate block / 2", "gain frame", case(rate_scale=0.5))]
    out += [(f"IGRF along the orbit from orbit {s}", "G(t) real field",
             case(field=igrf_orbit(s, period))) for s in (0, 4, 8, 12)]
    out += [("G_avg from the IGRF day (eq. 7.8 only)", "averaging",
             case(g_avg=averaged_control_input_igrf(c["I"])))]
    return out


def pair(mu: np.ndarray) -> complex:
    """The dominant multiplier with non-negative imaginary part."""
    mu = mu[np.argsort(-np.abs(mu))]
    return complex(mu[0].real, abs(mu[0].imag))


def gain_offset_pct(K) -> float:
    """Largest |K / K_7.8 - 1| over the printed non-zero entries [%]."""
    from adcskit.fsw.control import K_LQR_COMPASS1

    ref = np.asarray(K_LQR_COMPASS1)
    big = ref != 0
    return float(np.max(np.abs(np.asarray(K)[big] / ref[big] - 1)) * 100)


def rows() -> list[dict]:
    out = []
    for label, reading, p in variants():
        row = {"variant": label, "reading": reading}
        for gains in ("7.8", "7.9"):
            mu, K = multipliers_of(gains, p)
            z = pair(mu)
            if gains == "7.8":
                row["K_off_7.8_pct"] = gain_offset_pct(K)
            row |= {f"re_{gains}": z.real, f"im_{gains}": z.imag, f"abs_{gains}": abs(z),
                    f"phase_{gains}_deg": math.degrees(math.atan2(z.imag, z.real)),
                    f"to_printed_{gains}": abs(z - PUBLISHED[gains])}
        out.append(row)
    return out


def plot(table):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
    for ax, gains in zip(axes, ("7.8", "7.9"), strict=True):
        for k, r in enumerate(table):
            ax.scatter(r[f"re_{gains}"], r[f"im_{gains}"], marker="o^sDvx<>"[k % 8],
                       color=f"C{k % 10}", label=r["variant"], s=25)
        z = PUBLISHED[gains]
        ax.scatter(z.real, z.imag, marker="*", s=200, color="k", label="printed")
        theta = np.linspace(0, np.pi, 200)
        ax.plot(abs(z) * np.cos(theta), abs(z) * np.sin(theta), "k:", lw=0.8)
        ax.set_title(f"dominant multiplier, eq. {gains}")
        ax.set_xlabel("Re")
        ax.set_ylabel("Im")
        ax.set_aspect("equal", adjustable="datalim")
    axes[1].legend(fontsize=6, loc="center left", bbox_to_anchor=(1.02, 0.5))
    return fig


def main():
    table = rows()
    _study.publish(NAME, table, plot)


if __name__ == "__main__":
    main()

"""Facet (panel) model of the spacecraft and the surface forces on it.

Each flat facet k has an area A_k, an outward unit normal n_k and a centre r_k (both in body
axes, r_k measured from the centre of mass), optical coefficients rho_s + rho_d + rho_a = 1
and a drag coefficient C_D. Forces act at facet centres (centre of pressure = geometric centre
of the facet, Pareschi et al. 2024 §6.2-6.3; Gießelmann 2006 §3.2). Only facets facing the
flow or the Sun contribute; self-shadowing is not modelled (exact for convex bodies).

Aerodynamic force (Pareschi et al. 2024, eq. 13; Gießelmann 2006, eq. 3.3 and 3.b), with the
facet's own velocity w x r_k added to the velocity relative to the co-rotating atmosphere:

    v_k = v_rel + w x r_k,
    F_k = -1/2 rho C_D |v_k|^2 (n_k . v_hat_k) A_k v_hat_k   if n_k . v_hat_k > 0

Solar radiation pressure, P = flux / c, s the unit vector to the Sun, cos = n_k . s > 0:
    optical (Pareschi et al. 2024, eq. 12):
        F_k = -P A_k cos [(1 - rho_s) s + (2 rho_s cos + 2/3 rho_d) n_k]
    reflectance (Gießelmann 2006, eq. 3.5):  F_k = -P A_k cos (1 + r) s
and zero in shadow (scaled by the illumination fraction). Torque = sum_k r_k x F_k.
"""

import jax.numpy as jnp
import numpy as np

from adcskit._pytree import pytree_dataclass


@pytree_dataclass
class Facets:
    area_m2: jnp.ndarray  # (F,)
    normal_body: jnp.ndarray  # (F, 3) unit
    centre_body_m: jnp.ndarray  # (F, 3) from the centre of mass
    rho: jnp.ndarray  # (F, 3): specular, diffuse, absorbed
    drag_coefficient: jnp.ndarray  # (F,)
    deployed_only: jnp.ndarray  # (F,) 1 for facets that exist only once deployed

    def configured(self, deployed):
        """The facets of the stowed (deployed = False) or deployed configuration."""
        keep = 1.0 - self.deployed_only * (1.0 - jnp.asarray(deployed, float))
        return Facets(self.area_m2 * keep, self.normal_body, self.centre_body_m, self.rho,
                      self.drag_coefficient, self.deployed_only)


def facets_from_arrays(area, normal, centre, rho, cd, cg_m=(0.0, 0.0, 0.0),
                       deployed_only=None) -> Facets:
    """Facets with centres given from the geometric reference point, shifted to the CG."""
    normal = np.asarray(normal, float)
    normal = normal / np.linalg.norm(normal, axis=-1, keepdims=True)
    return Facets(
        area_m2=jnp.asarray(area, float), normal_body=jnp.asarray(normal),
        centre_body_m=jnp.asarray(np.asarray(centre, float) - np.asarray(cg_m, float)),
        rho=jnp.asarray(rho, float), drag_coefficient=jnp.asarray(cd, float),
        deployed_only=jnp.zeros(len(area)) if deployed_only is None
        else jnp.asarray(deployed_only, float),
    )


def box_facets(size_m, rho, cd, cg_m=(0.0, 0.0, 0.0), centre_m=(0.0, 0.0, 0.0)):
    """The six faces of a box of sides (lx, ly, lz) centred at ``centre_m`` (geometric frame)."""
    size = np.asarray(size_m, float)
    area, normal, centre = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            area.append(np.prod(np.delete(size, axis)))
            normal.append(n)
            centre.append(np.asarray(centre_m) + n * size[axis] / 2)
    return area, normal, centre, [rho] * 6, [cd] * 6


def drag_force_torque(f: Facets, v_rel_body, w_body, density):
    """Total aerodynamic force [N] and torque [N m] about the CG, body axes."""
    v = v_rel_body + jnp.cross(w_body, f.centre_body_m)  # (F, 3)
    speed = jnp.linalg.norm(v, axis=-1)
    v_hat = v / jnp.where(speed > 0, speed, 1.0)[:, None]
    cos = jnp.sum(f.normal_body * v_hat, -1)
    mag = -0.5 * density * f.drag_coefficient * speed**2 * jnp.where(cos > 0, cos, 0.0) * f.area_m2
    force = mag[:, None] * v_hat
    return jnp.sum(force, 0), jnp.sum(jnp.cross(f.centre_body_m, force), 0)


def srp_force_torque(f: Facets, sun_body, illumination, pressure, model="optical",
                     reflectance=0.0):
    """Total solar-radiation force [N] and torque [N m] about the CG, body axes."""
    cos = jnp.sum(f.normal_body * sun_body, -1)
    lit = jnp.where(cos > 0, cos, 0.0) * f.area_m2 * pressure * illumination  # (F,)
    if model == "optical":
        rho_s, rho_d = f.rho[:, 0], f.rho[:, 1]
        force = -lit[:, None] * ((1 - rho_s)[:, None] * sun_body
                                 + (2 * rho_s * cos + 2.0 / 3.0 * rho_d)[:, None] * f.normal_body)
    else:
        force = -(lit * (1 + reflectance))[:, None] * sun_body
    return jnp.sum(force, 0), jnp.sum(jnp.cross(f.centre_body_m, force), 0)


def microsat_facets(body, panels):
    """70 cm cube and, deployed, four 70 x 70 x 1 cm panels along +-y_b with normals +-z_b
    (Pareschi et al. 2024, §3.1); each panel contributes its two faces, both placed on the
    panel's mid-plane (thin plates, so that the symmetric spacecraft feels no SRP torque, as
    the document finds)."""
    area, normal, centre, rho, cd = box_facets([0.7, 0.7, 0.7], body, body[3])
    deployed_only = [0.0] * 6
    for y in (0.7, 1.4, -0.7, -1.4):
        for nz in (1.0, -1.0):
            area.append(0.49)
            normal.append([0.0, 0.0, nz])
            centre.append([0.0, y, 0.0])
            rho.append(panels)
            cd.append(panels[3])
            deployed_only.append(1.0)
    return area, normal, centre, rho, cd, deployed_only


def facets_from_config(spacecraft) -> Facets | None:
    """The facets of ``[spacecraft.geometry]`` (cube, box, microsat or custom), centres from the CG;
    None without a geometry."""
    g = spacecraft.geometry
    coeff = lambda c: (c.rho_s, c.rho_d, c.rho_a, c.drag_coefficient)  # noqa: E731
    if g.preset == "none":
        return None
    deployed_only = None
    if g.preset in ("cube", "box"):
        sides = [g.cube_side_m] * 3 if g.preset == "cube" else g.box_sides_m
        area, normal, centre, rho, cd = box_facets(sides, coeff(g.body)[:3],
                                                   g.body.drag_coefficient)
    elif g.preset == "microsat":
        area, normal, centre, rho4, _, deployed_only = microsat_facets(coeff(g.body),
                                                                       coeff(g.panels))
        rho = [r[:3] for r in rho4]
        cd = [r[3] for r in rho4]
        if spacecraft.inertia_deployed_kg_m2 is None:  # never stowed: panels always out
            deployed_only = None
    else:
        area = [f.area_m2 for f in g.facets]
        normal = [f.normal for f in g.facets]
        centre = [f.centre_m for f in g.facets]
        rho = [(f.rho_s, f.rho_d, f.rho_a) for f in g.facets]
        cd = [f.drag_coefficient for f in g.facets]
    return facets_from_arrays(area, normal, centre, rho, cd, spacecraft.cg_m, deployed_only)

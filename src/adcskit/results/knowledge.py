"""Attitude knowledge against the truth: the estimate's error and the filter's consistency.

The error of an estimate is the small rotation from it to the truth, in body axes,
dtheta = 2 vec(q_true q_est^-1) (sign of the scalar part positive), the error state of the
MEKF (Markley & Crassidis 2014, eq. 6.22). Its consistency is the normalised estimation error
squared, NEES = e^T P^-1 e with e = (dtheta, b_true - b_est) (Bar-Shalom, Li & Kirubarajan
2001, §5.4.2): for a consistent filter, the mean over N runs, times N, is chi-square with N n
degrees of freedom (n = 6 here), so its 95 % band is chi2(0.025, N n) / N .. chi2(0.975, N n)
/ N.
"""

import numpy as np


def attitude_error_rad(q_true, q_est):
    """2 vec(q_true q_est^-1), body axes [rad], for (..., 4) scalar-last quaternions."""
    q_true, q_est = np.asarray(q_true, float), np.asarray(q_est, float)
    tv, t4 = q_true[..., :3], q_true[..., 3:]
    ev, e4 = -q_est[..., :3], q_est[..., 3:]
    vec = t4 * ev + e4 * tv - np.cross(tv, ev)
    scalar = t4[..., 0] * e4[..., 0] - np.sum(tv * ev, -1)
    return 2.0 * vec * np.where(scalar < 0, -1.0, 1.0)[..., None]


def nees(ds) -> np.ndarray:
    """NEES of the logged MEKF estimate, (..., time): attitude and bias errors against the
    filter's logged covariance ``P_est``."""
    e = np.concatenate([np.radians(ds["att_error_est_deg"].values),
                        ds["gyro_bias_true"].values - ds["bias_est"].values], -1)
    P = ds["P_est"].values
    return np.einsum("...i,...i->...", e, np.linalg.solve(P, e[..., None])[..., 0])


def nees_band(n_runs: int, dof: int = 6, level: float = 0.95) -> tuple[float, float]:
    """The two-sided chi-square band of the run-averaged NEES."""
    from adcskit._chi_square import chi2_quantile

    tail = (1 - level) / 2
    return (chi2_quantile(tail, n_runs * dof) / n_runs,
            chi2_quantile(1 - tail, n_runs * dof) / n_runs)


def mode_names(ds) -> dict:
    """{mode index: name} from the ``mode`` signal's description ("active mode: 0 detumble,
    1 sun-safe, ..." of a mode sequence), "mode k" of another law's modes, {0: "all"} without
    modes."""
    if "mode" not in ds:
        return {0: "all"}
    text = ds["mode"].attrs.get("long_name", "")
    if text.startswith("active mode: "):  # a mode sequence's
        pairs = [item.strip().split(" ", 1) for item in
                 text.removeprefix("active mode: ").split(",")]
        return {int(k): name for k, name in pairs}
    return {int(k): f"mode {int(k)}" for k in np.unique(ds["mode"].values)}


def knowledge_history(ds, stride: int = 1) -> dict:
    """The per-sample quantities the consistency checks reduce, (run, time) arrays of a run or
    a batch, every ``stride``-th logged sample: "nees", "mode" (-1 where the estimate is not
    valid), "within_3_sigma" (run, time, axis); per sensor S, "nis_S", "updated_S" and the
    lag-one sums over each stride block, "lag1_S" = sum z_k . z_k+1, "energy_S" =
    sum |z_k|^2 and "pairs_S" over the consecutive samples both updated: the autocorrelation
    r = sum lag1 / sum energy of white innovations is ~ N(0, 1 / (d n)) for n pairs of
    d-dimensional vectors (Bar-Shalom, Li & Kirubarajan 2001, §5.4.2, the test of
    whiteness)."""
    from adcskit.fsw.estimation import NIS_DOF

    one = "run" not in ds.dims
    take = (lambda name: ds[name].values[None]) if one else (lambda name: ds[name].values)
    valid = take("est_valid").astype(bool)
    modes = take("mode").astype(int) if "mode" in ds else np.zeros(valid.shape, int)
    err, sigma = take("att_error_est_deg"), take("sigma_att_deg")
    out = {"nees": (nees(ds)[None] if one else nees(ds))[:, ::stride],
           "mode": np.where(valid, modes, -1)[:, ::stride],
           "within_3_sigma": (np.abs(err) <= 3 * sigma)[:, ::stride]}
    n = valid.shape[1]
    for sensor in NIS_DOF:
        if f"est_updated_{sensor}" not in ds:
            continue
        used = take(f"est_updated_{sensor}").astype(bool)
        z = take(f"est_innovation_{sensor}")
        pair = np.concatenate([used[:, :-1] & used[:, 1:], np.zeros((len(z), 1), bool)], 1)
        z_next = np.concatenate([z[:, 1:], np.zeros_like(z[:, :1])], 1)
        lag1 = np.sum(z * z_next, -1) * pair
        energy = np.sum(z**2, -1) * pair
        blocks = np.arange(0, n, stride)
        out.update({f"nis_{sensor}": take(f"est_nis_{sensor}")[:, ::stride],
                    f"updated_{sensor}": used[:, ::stride],
                    f"lag1_{sensor}": np.add.reduceat(lag1, blocks, axis=1),
                    f"energy_{sensor}": np.add.reduceat(energy, blocks, axis=1),
                    f"pairs_{sensor}": np.add.reduceat(pair.astype(float), blocks, axis=1)})
    return out


def consistency_by_mode(ds) -> dict:
    """``consistency_from_history`` of a run's or a batch's logged estimate."""
    return consistency_from_history(knowledge_history(ds), mode_names(ds))


def run_averaged_nees(hist: dict, index: int):
    """(the samples in mode ``index``, per time the runs in it, the times with any, and at
    those times the NEES averaged over those runs: sum_i e_i^T P_i^-1 e_i / n)."""
    sel = hist["mode"] == index
    counts = sel.sum(0)
    times = counts > 0
    mean = np.where(sel, hist["nees"], 0.0).sum(0)[times] / np.maximum(counts[times], 1)
    return sel, counts, times, mean


def consistency_from_history(hist: dict, names: dict) -> dict:
    """Per mode (``names``: index -> name): the run-averaged NEES at each sample over the runs
    in that mode with a valid estimate (``runs``: how many were in it at some time,
    ``runs_max``: the most at one time), its mean and the fraction of samples inside the
    two-sided 95 % band of as many runs (``nees_band``), the per-axis fraction of samples
    whose attitude error is within 3 sigma, and per sensor the mean NIS of its updates against
    its degrees of freedom and the lag-one autocorrelation of its whitened innovations (at the
    logging interval) with its 95 % bound 1.96 / sqrt(d n)."""
    from adcskit.fsw.estimation import NIS_DOF

    out = {}
    for index, name in names.items():
        sel, counts, times, mean = run_averaged_nees(hist, index)
        if not times.any():
            continue
        inside = np.zeros(mean.shape, bool)
        for n in np.unique(counts[times]):
            lo, hi = nees_band(int(n))
            at = counts[times] == n
            inside[at] = (mean[at] >= lo) & (mean[at] <= hi)
        entry = {"samples": int(sel.sum()), "times": int(times.sum()),
                 "runs": int(sel.any(1).sum()), "runs_max": int(counts.max()),
                 "nees_mean": float(mean.mean()),
                 "nees_dof": 6, "nees_band_all_runs": list(nees_band(int(counts.max()))),
                 "fraction_in_band": float(inside.mean()),
                 "within_3_sigma": hist["within_3_sigma"][sel].mean(0).tolist(), "sensors": {}}
        for sensor, dof in NIS_DOF.items():
            if f"updated_{sensor}" not in hist:
                continue
            used = hist[f"updated_{sensor}"] & sel
            if not used.any():
                continue
            pairs = float(hist[f"pairs_{sensor}"][sel].sum())
            energy = hist[f"energy_{sensor}"][sel].sum()
            entry["sensors"][sensor] = {
                "updates": int(used.sum()), "nis_mean": float(hist[f"nis_{sensor}"][used].mean()),
                "nis_dof": dof, "lag1_autocorrelation": float(
                    hist[f"lag1_{sensor}"][sel].sum() / energy) if energy > 0 else None,
                "lag1_bound_95": float(1.96 / np.sqrt(dof * pairs)) if pairs else None}
        out[name] = entry
    return out

"""B-dot detumbling with the first-order state-variable filter (Gießelmann 2006, §5.1).

Control law m = C dB/dt with C < 0 (eq. 5.9). The derivative comes from the state-variable
filter H(s) = s w_c / (s + w_c) (eq. 5.10-5.11), discretised at the sample time Ts:

    forward Euler (eq. 5.13):  Bdot(k) = w_c (B(k) - Bhat(k)),  Bhat(k+1) = Bhat(k) + Ts Bdot(k)
    exact (zero-order hold):   Bhat(k+1) = a Bhat(k) + (1 - a) B(k),  a = exp(-w_c Ts)

Numerical fact: at w_c = 2 rad/s and Ts = 0.5 s, w_c Ts = 1 and the forward-Euler form
gives Bhat(k+1) = B(k), i.e. exactly the backward difference (B(k) - B(k-1)) / Ts with no
smoothing; for w_c Ts > 2 it is unstable (|1 - w_c Ts| > 1). The exact form is stable for any
Ts. The filter state starts at zero, as in the document, so the first samples see a large
derivative (w_c B); ``engage_delay_s`` holds the command at zero meanwhile (§7.2.4: 5 s).
"""

import jax.numpy as jnp

from adcskit._pytree import pytree_dataclass, static


@pytree_dataclass
class StateVariableFilter:
    """First-order differentiator s w_c / (s + w_c) at sample time ``sample_time_s``."""

    cutoff_rad_s: float
    sample_time_s: float
    discretisation: str = static("forward-euler")

    def init(self):
        return jnp.zeros(3)

    def step(self, b_hat, b):
        b_dot = self.cutoff_rad_s * (b - b_hat)
        if self.discretisation == "forward-euler":
            b_hat_next = b_hat + self.sample_time_s * b_dot
        else:
            a = jnp.exp(-self.cutoff_rad_s * self.sample_time_s)
            b_hat_next = a * b_hat + (1.0 - a) * b
        return b_hat_next, b_dot


@pytree_dataclass
class BDotController:
    """m = C dB/dt from magnetometer samples (Gießelmann 2006, eq. 5.9-5.13)."""

    gain: float
    filter: StateVariableFilter
    engage_delay_samples: int = static(0)

    def init(self):
        return {"b_hat": self.filter.init(), "samples": jnp.zeros((), jnp.int64)}

    def step(self, state, b_meas):
        b_hat, b_dot = self.filter.step(state["b_hat"], b_meas)
        engaged = state["samples"] >= self.engage_delay_samples
        m_req = jnp.where(engaged, self.gain * b_dot, 0.0)
        return {"b_hat": b_hat, "samples": state["samples"] + 1}, m_req

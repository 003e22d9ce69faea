"""Mode sequences: a list of modes, each with its own law, and the transitions between them.

Every call steps every mode's law (so that a filter or an integrator is warm when its mode
starts) and applies the commands of the active one. Transition k of the active mode fires
once its condition has held for ``hold_s`` (integer samples); the first that fires, in list
order, switches the mode for the next call.

Time-tagged commands. A command forces its mode over [start, end) and the sequence then
resumes the mode it was in. A guarded command may pre-empt only some modes (its
``allowed`` mask over the autonomous mode): arriving in another mode it waits inside its
window until the sequence is in one it may pre-empt, or is dropped (``when_blocked``). Each
command's state is logged (``command_status``: 0 pending, 1 waiting, 2 running, 3 done,
4 dropped, 5 expired: it waited through its whole window, 6 aborted by a fault) with the
time it started (``command_start_s``, -1 before). While a command holds the mode the nominal
transitions wait; the fault transitions of the commanded mode are watched, and one that
fires ends the command (aborted) and enters its target.

Conditions (``CONDITIONS``): the body rate |w| (gyro, else the true rate) below a threshold;
the Sun seen by a sun sensor (else the on-board Sun out of eclipse); eclipse; a timer (time
in the mode); the attitude error of the mode's pointing law below a threshold; the estimate
converged: the estimator in front of the sequence (``readings["knowledge"]``,
``adcskit.fsw.estimation.Estimated``) valid, consistent (the MEKF's moving mean of NIS / dof
inside its chi-square bound: a sigma its own innovations contradict does not count) and its
largest attitude standard deviation, sqrt(max_i P_ii) over the three attitude-error entries of
its covariance, below a threshold; an access target in view or not (``adcskit.fsw.visibility``,
from the on-board references).

Faults (``FAULTS``): the body rate above a threshold; a wheel's measured speed above a
threshold; no valid star-tracker output (held for the outage time); a wheel reporting its
failure (``wheel_fault`` of the tachometer, ``adcskit.sensors.tachometer``: more wheels
report a fault than when a wheel-failed transition last fired, so that the failure is acted on
once and a mode entered later with the wheel still failed does not fire again); estimator
divergence, the normalised innovation test (Bar-Shalom, Li & Kirubarajan 2001, §5.4.2): a
consistent filter's innovations nu with covariance S give NIS = nu^T S^-1 nu ~ chi^2(m), m = 3
for a star-tracker update and 2 for a unit vector's (``estimation.NIS_DOF``); the MEKF keeps the
largest of the n updates of a step, whose distribution under consistency is
P(max <= x) >= F_3(x)^n (independent updates; chi^2(2) lies below chi^2(3)), so the step fails
the test at a false-alarm probability of at most alpha when

    max NIS > F_m^-1((1 - alpha)^(1/n))

(``adcskit._chi_square.chi2_quantile``; for n = 1 and alpha = 1e-4, 21.1, the MEKF's own reset
level), and the transition fires after ``for_s`` of consecutive failed samples (alpha^N for
independent steps).

Logged: ``mode`` (the index of the active mode), ``transition`` (the index of the last
transition that fired, in the order of the modes' lists, -1 before any) and the commands'
states where the sequence is ``tracked`` or waits for a target (a sequence with neither logs
what it always did: its program, and its bits, unchanged), and the pointing signals of the
active pointing law (of the first pointing mode while a non-pointing mode is active).
"""

import jax.numpy as jnp
import numpy as np

from adcskit._pytree import pytree_dataclass, static
from adcskit.component import Signal
from adcskit.constants import RAD_S_PER_RPM
from adcskit.controller import Law
from adcskit.fsw.bdot import BDotController
from adcskit.fsw.idle import Idle
from adcskit.fsw.pointing import PointingController
from adcskit.fsw.visibility import TargetVisibility
from adcskit.scenario.access import target_index
from adcskit.scenario.laws import SEQUENCE
from adcskit.scenario.pointing import FAULT_CONDITIONS, NOMINAL_CONDITIONS

CONDITIONS = NOMINAL_CONDITIONS
FAULTS = FAULT_CONDITIONS
NIS_DOF = 3  # each MEKF update's innovation: a 3-vector
MAX_UPDATES = 4  # the MEKF's updates in a step: star tracker, magnetometer, Sun, horizon
PENDING, WAITING, RUNNING, DONE, DROPPED, EXPIRED, ABORTED = range(7)
COMMAND_STATES = ("pending", "waiting", "running", "done", "dropped", "expired", "aborted")


def divergence_thresholds(false_alarm: float, dof: int = NIS_DOF,
                          max_updates: int = MAX_UPDATES) -> np.ndarray:
    """F_m^-1((1 - alpha)^(1/n)) for n = 0 .. max_updates updates (n = 0: inf, no test)."""
    from adcskit._chi_square import chi2_quantile

    n = np.arange(1, max_updates + 1)
    return np.concatenate([[np.inf], chi2_quantile((1 - false_alarm) ** (1 / n), dof)])


def wheel_faults(readings):
    """How many wheels report a fault (``wheel_fault`` of the tachometer; 0 without it)."""
    if "wheel_fault" not in readings:
        return jnp.zeros((), jnp.int64)
    return jnp.sum(readings["wheel_fault"].astype(jnp.int64))


@pytree_dataclass
class TransitionRule:
    source: int  # mode index it leaves
    target: int
    threshold: float  # rad/s, deg or rad/s of wheel speed
    hold_samples: int
    condition: str = static("timer")
    visibility: TargetVisibility | None = None  # target-visible, target-hidden
    nis_thresholds: jnp.ndarray | None = None  # estimate-diverged: by the step's updates

    @property
    def fault(self) -> bool:
        return self.condition in FAULTS


def _rule(i, tr, seq, ts, scenario) -> TransitionRule:
    threshold = {"rate-below": tr.threshold_rad_s, "rate-above": tr.threshold_rad_s,
                 "wheel-speed-above": (tr.threshold_rpm or 0.0) * RAD_S_PER_RPM,
                 }.get(tr.when, tr.threshold_deg or 0.0)
    visibility = (TargetVisibility.from_config(
        scenario.targets[target_index(scenario.targets, tr.target)], scenario)
        if tr.when in ("target-visible", "target-hidden") else None)
    nis = (jnp.asarray(divergence_thresholds(tr.false_alarm))
           if tr.when == "estimate-diverged" else None)
    return TransitionRule(i, seq.index(tr.to), threshold, round(tr.for_s / ts),
                          condition=tr.when, visibility=visibility, nis_thresholds=nis)


def tracked(seq) -> bool:
    """The commands' states are tracked (and logged): a command is guarded or a transition
    watches a fault. Otherwise a command simply holds its window, as it always did (the
    program, and its bits, those of a sequence without either)."""
    guarded = any(c.preempts is not None or c.never_preempts for c in seq.commands)
    return guarded or any(tr.when in FAULTS for m in seq.modes for tr in m.transitions)


@pytree_dataclass
class SequenceController(Law):
    laws: tuple  # one per mode: BDotController, PointingController or Idle
    transitions: tuple  # of TransitionRule
    command_modes: jnp.ndarray  # (C,) int
    command_windows_s: jnp.ndarray  # (C, 2) [start, end)
    command_allowed: jnp.ndarray  # (C, M) bool: command c may pre-empt mode m
    command_drops: jnp.ndarray  # (C,) bool: dropped (not waiting) when it may not pre-empt
    initial_mode: int
    sample_time_s: float
    start_time_s: float
    mode_names: tuple = static(())
    tracked: bool = static(False)  # guarded commands or fault transitions: commands' states
    logs_transitions: bool = static(False)  # tracked, or a transition waits for a target
    rules = SEQUENCE
    ephemeris_needs = ("onboard_r_eci", "onboard_v_eci", "onboard_sun_eci", "onboard_b_eci",
                       "onboard_eclipse")

    @classmethod
    def from_config(cls, table, clock, scenario):
        """``[fsw.sequence]``: each mode's law built from its table (B-dot from [fsw.bdot],
        pointing from [fsw.pointing] with the mode's guidance and dumping), the transitions'
        holds in samples, the commands' windows and guards."""
        seq, ts = table, clock.fsw_period_s
        names = [m.name for m in seq.modes]

        def law(mode):
            if mode.law == "bdot":
                return BDotController.from_config(scenario.fsw.bdot, clock, scenario)
            if mode.law == "pointing":
                return PointingController.from_config(scenario.fsw.pointing, clock, scenario,
                                                      guidance=mode.guidance,
                                                      dumping=mode.dumping)
            return Idle()

        transitions = tuple(_rule(i, tr, seq, ts, scenario)
                            for i, m in enumerate(seq.modes) for tr in m.transitions)
        return cls(
            laws=tuple(law(m) for m in seq.modes), transitions=transitions,
            command_modes=jnp.asarray([seq.index(c.mode) for c in seq.commands], jnp.int64),
            command_windows_s=jnp.asarray([[c.start_s, c.end_s] for c in seq.commands],
                                          float).reshape(-1, 2),
            command_allowed=jnp.asarray([c.allowed(names) for c in seq.commands],
                                        bool).reshape(-1, len(names)),
            command_drops=jnp.asarray([c.when_blocked == "drop" for c in seq.commands], bool),
            initial_mode=seq.index(seq.initial_mode), sample_time_s=ts,
            start_time_s=clock.fsw_phase_steps * clock.step_s,
            mode_names=tuple(names), tracked=tracked(seq),
            logs_transitions=tracked(seq) or any(
                tr.when in ("target-visible", "target-hidden")
                for m in seq.modes for tr in m.transitions))

    @classmethod
    def computed_gains(cls, scenario):
        """The gains of the laws its modes use: B-dot's and pointing's."""
        used = {m.law for m in scenario.fsw.sequence.modes}
        return {**(BDotController.computed_gains(scenario) if "bdot" in used else {}),
                **(PointingController.computed_gains(scenario) if "pointing" in used else {})}

    @property
    def signals(self):
        names = ", ".join(f"{i} {n}" for i, n in enumerate(self.mode_names))
        pointing = next((law.signals for law in self.laws
                         if isinstance(law, PointingController)), ())
        out = (Signal("mode", "1", f"active mode: {names}"),)
        if self.logs_transitions:
            out += (Signal("transition", "1", "index of the last transition that fired, in the "
                           "order of the modes' lists (-1: none yet)"),)
        if self.tracked and len(self.command_modes):
            states = ", ".join(f"{i} {n}" for i, n in enumerate(COMMAND_STATES))
            out += (Signal("command_status", "1", f"each time-tagged command: {states}",
                           ("command",)),
                    Signal("command_start_s", "s", "when each command started (-1: not yet)",
                           ("command",)))
        return out + tuple(pointing)

    def _pointing_indices(self):
        return [i for i, law in enumerate(self.laws) if isinstance(law, PointingController)]

    def init(self):
        t0 = jnp.asarray(self.start_time_s, float)
        n = len(self.command_modes)
        status, started = jnp.full(n, PENDING, jnp.int64), jnp.full(n, -1.0)
        if self.tracked:
            status, started = self.advance_commands(
                status, started, t0, jnp.asarray(self.initial_mode, jnp.int64),
                jnp.array(False))
        forced, command_mode = self.commanded(status, t0)
        out = {"laws": tuple(law.init() for law in self.laws),
               "mode": jnp.where(forced, command_mode, self.initial_mode),
               "autonomous": jnp.asarray(self.initial_mode, jnp.int64),
               "held": jnp.zeros(len(self.transitions), jnp.int64), "t": t0}
        if self.logs_transitions:
            out["transition"] = jnp.full((), -1, jnp.int64)
        if self.tracked:
            out.update(command_status=status, command_start_s=started,
                       wheel_faults_known=jnp.zeros((), jnp.int64))
        return out

    def condition(self, rule, readings, refs, errors, s):
        t = s["t"]
        w = readings["w_meas"] if "w_meas" in readings else readings["w_true"]
        if rule.condition == "rate-below":
            return jnp.linalg.norm(w) < rule.threshold
        if rule.condition == "rate-above":
            return jnp.linalg.norm(w) > rule.threshold
        if rule.condition == "sun-visible":
            return readings["sun_valid"] if "sun_valid" in readings else refs["eclipse"] < 0.5
        if rule.condition == "eclipse":
            return refs["eclipse"] >= 0.5
        if rule.condition == "error-below":
            return errors[rule.source] < rule.threshold
        if rule.condition == "estimate-converged":
            k = readings["knowledge"]
            variance = jnp.max(jnp.diagonal(k["P"])[:3])
            consistent = k.get("consistent", jnp.array(True))
            return k["valid"] & consistent & (variance < jnp.radians(rule.threshold) ** 2)
        if rule.condition == "estimate-diverged":
            k = readings["knowledge"]
            n = jnp.clip(k["updates"], 0, len(rule.nis_thresholds) - 1)
            return k["valid"] & (k["nis"] > rule.nis_thresholds[n])
        if rule.condition == "target-visible":
            return rule.visibility.margin_deg(refs, t) >= 0
        if rule.condition == "target-hidden":
            return rule.visibility.margin_deg(refs, t) < 0
        if rule.condition == "wheel-speed-above":
            return jnp.max(jnp.abs(readings["wheel_speed_meas"])) > rule.threshold
        if rule.condition == "star-tracker-outage":
            return ~readings["st_valid"]
        if rule.condition == "wheel-failed":
            return wheel_faults(readings) > s["wheel_faults_known"]
        return jnp.array(True)  # timer: the hold alone

    def step(self, s, readings, refs):
        t = s["t"]
        mode = s["mode"]
        states, commands = zip(*(law.step(st, readings, refs)
                                 for law, st in zip(self.laws, s["laws"], strict=True)),
                               strict=True)
        pointing = self._pointing_indices()
        errors = {i: states[i]["attitude_error_deg"] for i in pointing}
        cmd = {}
        for key, size in (("m_req", 3), ("wheel_torque", None)):
            options = [(i, c[key]) for i, c in enumerate(commands) if key in c]
            if not options:
                continue
            zero = jnp.zeros_like(options[0][1]) if size is None else jnp.zeros(size)
            cmd[key] = sum(jnp.where(mode == i, value, zero) for i, value in options)
        # transitions of the autonomous mode, or, while a command holds the mode, the fault
        # transitions of the commanded one (tracked); a condition's hold is counted in samples
        auto = s["autonomous"]
        busy = self.commanded(s.get("command_status"), t)[0]
        held, fired, target = [], jnp.array(False), auto
        out = {k: s[k] for k in ("transition", "wheel_faults_known") if k in s}
        for k, rule in enumerate(self.transitions):
            if self.tracked:
                watched = jnp.where(busy, mode, auto) == rule.source
                if not rule.fault:
                    watched = watched & ~busy
            else:
                watched = auto == rule.source
            ok = watched & self.condition(rule, readings, refs, errors, s)
            count = jnp.where(ok, s["held"][k] + 1, 0)
            fire = ok & (count >= jnp.maximum(rule.hold_samples, 1)) & ~fired
            target = jnp.where(fire, rule.target, target)
            if self.logs_transitions:
                out["transition"] = jnp.where(fire, k, out["transition"])
            if rule.condition == "wheel-failed":
                out["wheel_faults_known"] = jnp.where(fire, wheel_faults(readings),
                                                      out["wheel_faults_known"])
            fired = fired | fire
            held.append(count)
        held = jnp.stack(held) if held else s["held"]
        t_next = t + self.sample_time_s
        if self.tracked:  # a fault may have ended the command: it fires while busy
            auto_next = target
            held = jnp.where(fired, 0, held)
            out["command_status"], out["command_start_s"] = self.advance_commands(
                s["command_status"], s["command_start_s"], t_next, auto_next, fired)
        else:  # transitions wait while a command holds the mode
            auto_next = jnp.where(busy, auto, target)
            held = jnp.where(busy | fired, 0, held)
        forced, command_mode = self.commanded(out.get("command_status"), t_next)
        return {"laws": tuple(states), "mode": jnp.where(forced, command_mode, auto_next),
                "autonomous": auto_next, "held": held, "t": t_next, **out}, cmd

    def advance_commands(self, status, started, t, auto, fault):
        """The commands' states at t (module docstring) with the autonomous mode ``auto``;
        ``fault``: a fault transition fired (a running command is aborted)."""
        if not len(self.command_modes):
            return status, started
        start, end = self.command_windows_s[:, 0], self.command_windows_s[:, 1]
        arrived = t >= start
        over = t >= end
        may = self.command_allowed[:, auto]
        begin = ((status == PENDING) | (status == WAITING)) & arrived & ~over & may
        new = jnp.where(begin, RUNNING, status)
        new = jnp.where((status == PENDING) & arrived & ~over & ~may,
                        jnp.where(self.command_drops, DROPPED, WAITING), new)
        new = jnp.where(((status == PENDING) | (status == WAITING)) & over, EXPIRED, new)
        new = jnp.where((status == RUNNING) & over, DONE, new)
        new = jnp.where((status == RUNNING) & ~over & fault, ABORTED, new)
        return new, jnp.where(begin, t, started)

    def commanded(self, status, t):
        """(a command holds the mode at t, its mode): the first running command's, or, not
        ``tracked``, the first whose window contains t."""
        if not len(self.command_modes):
            return jnp.array(False), jnp.zeros((), jnp.int64)
        if self.tracked:
            running = status == RUNNING
            return jnp.any(running), self.command_modes[jnp.argmax(running)]
        inside = (t >= self.command_windows_s[:, 0]) & (t < self.command_windows_s[:, 1])
        return jnp.any(inside), self.command_modes[jnp.argmax(inside)]

    def estimates(self, s):
        out = {"mode": s["mode"]}
        if self.logs_transitions:
            out["transition"] = s["transition"]
        if self.tracked and len(self.command_modes):
            out["command_status"] = s["command_status"]
            out["command_start_s"] = s["command_start_s"]
        pointing = self._pointing_indices()
        if pointing:
            signals = self.laws[pointing[0]].estimates(s["laws"][pointing[0]])
            for key in signals:
                if key == "mode":
                    continue
                out[key] = signals[key]
                for i in pointing[1:]:
                    out[key] = jnp.where(s["mode"] == i, s["laws"][i][key], out[key])
        return out

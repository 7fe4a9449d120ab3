"""BrakingController: a braking law sampled and held at the control rate, then a stop that holds."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_brake.braking import BrakingLaw
from drake_brake.braking.latch import HoldLatch, check_rest_velocity
from drake_brake.checks import check_positive
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.systems.failsafe import SAFETY_ERRORS, FailureLog

# The hold's discrete state: [holding (0/1), done (0/1), q_hold (n)].
HOLDING, DONE, Q_HOLD = 0, 1, 2
# The sample the law's torque is computed from on demand: [pending (0/1), x = [q; v] (2n)].
PENDING, X = 0, 1


def compiled_law(plant: MultibodyPlant, law: BrakingLaw):
    """(terms, torque, note) for compiled=True: kernel/chain.py's terms and, where kernel/
    bang_bang.py covers the law, its compiled torque ("compiled"); Drake's terms and the Python
    law where the chain kernel does not cover the plant ("python: why")."""
    from drake_brake.kernel import bang_bang
    from drake_brake.kernel.chain import compiled_terms

    terms, note = compiled_terms(plant)
    if note != "compiled":
        return terms, None, note

    why = bang_bang.covers(law, bang_bang.TORQUE_LAWS)
    if why:
        return terms, None, f"compiled terms; python: {why}"
    return terms, bang_bang.CompiledLaw(chain=terms.chain, law=law), "compiled"


class BrakingController(LeafSystem):
    """Evaluates a braking law on the measured state every control period and holds the torque
    (zero-order hold, as the real robot's 1 kHz loop does); with a hold (rest_velocity given),
    holds the arm where it stopped.

    .. pydrake_system::

        name: BrakingController
        input_ports:
        - state
        - fired
        output_ports:
        - actuation
        - holding

    ``state`` is the plant's [q; v]; ``actuation`` the joint torques, |τ| ≤ the law's
    torque_limit(g): limit_scale·τ_max, or τ_max on a joint whose weight that cannot hold.
    The held torque is discrete state, updated at initialization and every control period
    (law.control_period). `law` is built outside (make_law), so that the predictors can be given
    the very same object.

    The hold (only with ``rest_velocity``; ``fired`` and ``holding`` exist only then): the update
    at t_k latches "holding" — discrete state [holding, done, q_hold], q_hold = q(t_k) — when the
    trigger's ``fired`` is set (> 0.5, or NaN as the TorqueSwitch reads it) and either the arm is
    at rest (every |q̇_i| ≤ rest_velocity) or "done": the law's torque of t_k−1, by the model
    (q̇ + dt·M⁻¹(τ − C q̇ − g)), brought every |q̇_i| ≤ rest_velocity. The second matters when
    the truth is heavier than the model: the law's dead-beat end then leaves the arm creeping at
    dt·M⁻¹Δg (~0.02 rad/s for an unknown 2 kg on the LWR), above rest_velocity for ever. In a
    true model "done" at t_k−1 means at rest at t_k, so the latch tick is the same. Joint
    damping is "done" only near rest, and against a torque error it creeps at K_d⁻¹δ instead:
    with `uncertain` (plants of the arms the declared ranges allow) the latch also takes that
    creep (braking/latch.py HoldLatch, the rule the range's predictors end their paths on).
    ``rest_velocity`` is one speed or one per joint: with sensor noise, rest as far as the
    estimate can tell (layer/estimation.py latch_velocity: the estimate's own velocity σ per joint).
    From that update on the torque is

        τ = M(q)(ω²(q_hold − q) − 2ζω q̇) + C q̇ + g(q),  clipped to ±law.torque_limit(g),

    a PD position hold at the stop configuration with gravity compensation (the LWR's controlled
    stop, before its brakes engage), with the gains of a critically damped (ζ = 1) second-order
    error of natural frequency ω whatever the inertia, since they are scaled by the model's M.
    A payload the model does not know exactly leaves a steady offset e ≈ (ω² M)⁻¹ Δg, which the
    PD term takes up (no integral action: the offset is small and nothing can wind up). The
    latch never releases by itself: neither "fired" going back nor motion unlatches it. Until it
    latches the output is the law's, unchanged, so the hold changes nothing before the arm is at
    rest. ``fired`` is the trigger's state output, read in the same discrete-update group as the
    trigger's own update: the hold sees the trigger's decision of the previous tick (one tick
    after the switch), which only matters if the arm is at rest when the trigger fires.

    On demand (with the hold): until ``fired`` is seen, an update only samples x(t_k) (discrete
    state [pending, x]) and ``actuation`` computes the law's torque from that sample when it is
    read, which the TorqueSwitch does only once the trigger has fired: the same torque from the
    same state, without a law evaluation at every tick of the nominal motion (a tenth of a run).
    Should that torque fail (non-finite), the output is the last one updated; the next update,
    the first to see ``fired``, computes it again to log the failure at the tick it was due.
    """

    def __init__(
        self,
        *,
        plant: MultibodyPlant,
        law: BrakingLaw,
        rest_velocity: float | np.ndarray | None = None,
        hold_frequency: float = 200.0,
        hold_damping_ratio: float = 1.0,
        uncertain: Sequence[MultibodyPlant] = (),
        compiled: bool = False,
    ):
        super().__init__()
        self.failures = FailureLog()  # ticks whose torque could not be computed
        self._n = plant.num_positions()
        if law.n != self._n:
            raise DrakeBrakeError(f"braking: law has {law.n} joints, plant {self._n}")
        self.law = law
        self._dynamics, self._compiled, self.kernel_note = (
            compiled_law(plant, law) if compiled else (Dynamics(plant), None, "python")
        )
        self._state = self.DeclareVectorInputPort("state", 2 * self._n)
        self._torque = self.DeclareDiscreteState(self._n)
        self.rest_velocity = None
        if rest_velocity is None:
            self.DeclareStateOutputPort("actuation", self._torque)
        else:
            self._pending = self.DeclareDiscreteState(np.zeros(X + 2 * self._n))
            self.DeclareVectorOutputPort(
                "actuation", self._n, self._calc_actuation, prerequisites_of_calc={self.xd_ticket()}
            )
            self.rest_velocity = check_rest_velocity(rest_velocity, self._n)
            self.latch = HoldLatch(
                law=law,
                rest_velocity=self.rest_velocity,
                uncertain=[Dynamics(p) for p in uncertain],
            )
            self.hold_frequency = check_positive("hold.frequency", hold_frequency, "rad/s")
            self.hold_damping_ratio = check_positive("hold.damping_ratio", hold_damping_ratio, "")
            if self.hold_frequency * law.control_period > 0.5:
                raise DrakeBrakeError(
                    f"hold.frequency must be ≤ 0.5 / control_period = "
                    f"{0.5 / law.control_period:.4g} rad/s, got {hold_frequency}"
                )
            self._fired = self.DeclareVectorInputPort("fired", 1)
            self._hold = self.DeclareDiscreteState(np.zeros(Q_HOLD + self._n))
            self.DeclareVectorOutputPort(
                "holding",
                1,
                lambda context, output: output.SetAtIndex(
                    0, context.get_discrete_state(self._hold).GetAtIndex(HOLDING)
                ),
                prerequisites_of_calc={self.xd_ticket()},
            )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=law.control_period, offset_sec=0.0, update=self._update
        )
        # At initialization the torque is computed: the one held should an on-demand one fail.
        self.DeclareInitializationDiscreteUpdateEvent(
            update=lambda context, state: self._update(context, state, on_demand=False)
        )

    def torque(self, x: np.ndarray) -> np.ndarray:
        """The braking torque for the state x = [q; v]."""
        return self._law_torque(x)[0]

    def _law_torque(self, x: np.ndarray, latching: bool = False) -> tuple[np.ndarray, bool]:
        """(τ, done): the law's torque, and, when `latching` (braking with a hold), whether the
        hold may latch (HoldLatch: done, or joint damping's creep); False otherwise, without
        evaluating the latch (it may cost a model evaluation per declared corner)."""
        q, v = x[: self._n], x[self._n :]
        if self._compiled is not None:
            tau, M, Cv, g = self._compiled(q, v)
        else:
            M, Cv, g = self._dynamics.terms(q, v)
            tau = self.law(M, Cv, g, v)
        if self.rest_velocity is None or not latching:
            return tau, False
        return tau, self.latch(q, v, M, Cv, g, tau)

    def hold_torque(self, q_hold: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The holding torque at q_hold for the state x = [q; v] (needs a hold)."""
        q, v = x[: self._n], x[self._n :]
        w, zeta = self.hold_frequency, self.hold_damping_ratio
        M, Cv, g = self._dynamics.terms(q, v)
        tau = M @ (w * w * (np.asarray(q_hold) - q) - 2.0 * zeta * w * v) + Cv + g
        limit = self.law.torque_limit(g)
        return np.clip(tau, -limit, limit)

    def _calc_actuation(self, context, output) -> None:
        pending = context.get_discrete_state(self._pending).get_value()
        if pending[PENDING] > 0.5:
            try:
                tau = self.torque(pending[X:])
                if np.all(np.isfinite(tau)):
                    output.SetFromVector(tau)
                    return
            except SAFETY_ERRORS:
                pass  # logged by the next update (_log_pending)
        output.SetFromVector(context.get_discrete_state(self._torque).get_value())

    def _checked(self, tau: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(tau)):
            raise DrakeBrakeError(f"braking controller: non-finite torque {tau.tolist()}")
        return tau

    def _update(self, context, discrete_state, on_demand: bool = True) -> EventStatus:
        try:
            x = self._state.Eval(context)
            if self.rest_velocity is None:
                tau = self._checked(self.torque(x))
            elif on_demand and self._sample(context, x, discrete_state):
                return EventStatus.Succeeded()
            else:
                hold = discrete_state.get_mutable_vector(self._hold)
                tau = self._checked(self._update_hold(context, x, hold))
        except SAFETY_ERRORS as e:
            # No torque from this state (it, or the law, failed): keep sending the last one,
            # the braking torque of the tick before; the run goes on and reports the failure.
            self.failures.record(context.get_time(), e)
            tau = discrete_state.get_vector(self._torque).get_value().copy()
        discrete_state.get_mutable_vector(self._torque).SetFromVector(tau)
        return EventStatus.Succeeded()

    def _sample(self, context, x: np.ndarray, discrete_state) -> bool:
        """Before ``fired`` is seen: only x(t_k) is kept, for the torque on demand (True).
        From the update that first sees it the torque is computed here (False), the previous
        tick's on-demand one first, as the torque held should this tick's fail."""
        pending = discrete_state.get_mutable_vector(self._pending)
        fired = self._fired.Eval(context)[0]
        holding = context.get_discrete_state(self._hold).GetAtIndex(HOLDING) > 0.5
        if not (math.isnan(fired) or fired > 0.5 or holding):
            pending.SetFromVector(np.concatenate([[1.0], x]))
            discrete_state.get_mutable_vector(self._hold).SetAtIndex(DONE, 0.0)
            return True
        old = context.get_discrete_state(self._pending).get_value()
        if old[PENDING] > 0.5:
            pending.SetAtIndex(PENDING, 0.0)
            self._log_pending(context, old[X:], discrete_state)
        return False

    def _log_pending(self, context, x: np.ndarray, discrete_state) -> None:
        """The on-demand torque of the tick before, computed again (the same state, the same
        result) so that its failure is logged at its own tick, and held as the last good one."""
        try:
            tau = self._checked(self.torque(x))
            discrete_state.get_mutable_vector(self._torque).SetFromVector(tau)
        except SAFETY_ERRORS as e:
            self.failures.record(context.get_time() - self.law.control_period, e)

    def _update_hold(self, context, x: np.ndarray, hold) -> np.ndarray:
        old = context.get_discrete_state(self._hold).get_value()
        if old[HOLDING] > 0.5:
            return self.hold_torque(old[Q_HOLD:], x)
        fired = self._fired.Eval(context)[0]
        fired = math.isnan(fired) or fired > 0.5
        at_rest = bool(np.all(np.abs(x[self._n :]) <= self.rest_velocity))
        if fired and (at_rest or old[DONE] > 0.5):
            q_hold = x[: self._n].copy()
            hold.SetFromVector(np.concatenate([[1.0, 1.0], q_hold]))
            return self.hold_torque(q_hold, x)
        tau, done = self._law_torque(x, latching=fired)
        hold.SetAtIndex(DONE, 1.0 if done else 0.0)
        return tau

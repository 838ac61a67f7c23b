"""The controller's states, as ControlStatus.state carries them on the wire (the one list of them)."""
import enum


class ControlState(enum.StrEnum):
    """A str: compares equal to the text in ControlStatus.state, so bag readers need not import this."""

    IDENTIFYING = "identifying"  # building the plant, loading or farming the identification database
    SETTLING = "settling"  # database ready: waiting for a settled revolution of the baseline
    CONTROLLING = "controlling"  # a control step was taken (Eq. 6)
    CONVERGED = "converged"  # the step met the u and J tolerances
    HALVING = "halving"  # the measured J rose past safety.max_cost_increase: the step was halved
    REJECTED = "rejected"  # the measurement was refused (non-finite, wrong length): no step
    STEP_LIMIT = "step_limit"  # the last allowed control step (max_steps) without convergence
    FAULT = "fault"  # identification failed, or too many measurements in a row were rejected
    FINISHED = "finished"  # the final measurement under the last command


# States before the loop's first control step, and the states that report a control step taken.
BEFORE_LOOP = frozenset({ControlState.IDENTIFYING, ControlState.SETTLING})
STEP_STATES = frozenset({ControlState.CONTROLLING, ControlState.CONVERGED, ControlState.HALVING,
                         ControlState.REJECTED, ControlState.STEP_LIMIT})

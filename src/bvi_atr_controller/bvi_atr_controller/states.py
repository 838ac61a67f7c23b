"""The controller's states, as ControlStatus.state carries them on the wire (the one list of them)."""
import enum


class ControlState(enum.StrEnum):
    """A str: compares equal to the text in ControlStatus.state, so bag readers need not import this."""

    IDENTIFYING = "identifying"  # building the plant, loading or farming the identification database
    SETTLING = "settling"  # database ready: waiting for a settled revolution of the baseline
    CONTROLLING = "controlling"  # a control step was taken (Eq. 6)
    CONVERGED = "converged"  # the step met the u and J tolerances
    STEP_UNDONE = "step_undone"  # the measured J missed the predicted decrease: back to the best point, shorter step
    REJECTED = "rejected"  # the measurement was refused (non-finite, wrong length): no step
    STEP_LIMIT = "step_limit"  # the last allowed control step (max_steps) without convergence
    FAULT = "fault"  # identification failed, or too many measurements in a row were rejected
    FINISHED = "finished"  # the final measurement under the last command
    HOLDING = "holding"  # the acoustics is gone (no harmonics writer alive): the command in force stays


# States before the loop's first control step, and the states that report a control step taken.
BEFORE_LOOP = frozenset({ControlState.IDENTIFYING, ControlState.SETTLING})
NO_MEASUREMENT = BEFORE_LOOP | {ControlState.HOLDING}  # statuses that carry no measurement of the loop
STEP_STATES = frozenset({ControlState.CONTROLLING, ControlState.CONVERGED, ControlState.STEP_UNDONE,
                         ControlState.REJECTED, ControlState.STEP_LIMIT})

# The ControlStatus fields a per-step summary reports (demo and study): what the loop optimised and how
# its model's predictions held.
STEP_FIELDS = ("control_step", "state", "cost", "cost_output", "cost_control", "predicted_cost", "cost_ratio",
               "best_cost", "trust_radius_rad")


def step_line(row: dict) -> str:
    """One summary line of a STEP_FIELDS row."""
    return (f"step {row['control_step']} {row['state']}: J {row['cost']:.5g} = z'Wz z {row['cost_output']:.5g} + "
            f"u'Wu u {row['cost_control']:.4g}; measured/predicted decrease {row['cost_ratio']:.3g}; "
            f"next predicted J {row['predicted_cost']:.5g}")

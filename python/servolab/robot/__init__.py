"""The 2-link planar arm in Python: rigid-body model, trajectories and joint controllers.

* :mod:`servolab.robot.arm` -- :class:`ArmParameters` and the arm's kinematics,
  Jacobian, inverse kinematics (both elbow branches), statics and dynamics
  (lecture notes ch. 4-7): the reference for tests and the model inside
  model-based controllers;
* :mod:`servolab.robot.trajectory` -- point-to-point joint moves (cubic,
  quintic; given duration or limits) and straight tip lines;
* :mod:`servolab.robot.control` -- multi-joint controllers for
  :func:`servolab.cosimulate`: independent joint PID, PD + gravity
  compensation, computed torque, compliance control, and a torque-to-voltage
  adapter for motor-driven plants.

Only numpy is imported.
"""

from .arm import (
    ELBOW_BRANCHES,
    ArmParameters,
    coriolis_matrix,
    coriolis_vector,
    endpoint_torque,
    forward_dynamics,
    forward_kinematics,
    gravity,
    holding_torque,
    inertia_matrix,
    inverse_dynamics,
    inverse_kinematics,
    jacobian,
    jacobian_derivative,
    kinetic_energy,
    potential_energy,
    tip_position,
    tip_velocity,
)
from .control import (
    ComplianceControl,
    ComputedTorque,
    DriveParameters,
    IndependentJointPID,
    JointController,
    JointFeedback,
    PDGravity,
    TorqueToVoltage,
    encoder_feedback,
    joint_stiffness,
)
from .trajectory import PROFILES, CartesianLine, PointToPoint, TrajectorySample, shortest_duration

__all__ = [
    "ArmParameters", "forward_kinematics", "tip_position", "tip_velocity", "jacobian",
    "jacobian_derivative", "inverse_kinematics", "inertia_matrix", "coriolis_matrix",
    "coriolis_vector", "gravity", "inverse_dynamics", "forward_dynamics", "endpoint_torque",
    "holding_torque", "kinetic_energy", "potential_energy", "ELBOW_BRANCHES",
    "TrajectorySample", "PointToPoint", "CartesianLine", "shortest_duration", "PROFILES",
    "JointFeedback", "encoder_feedback", "JointController", "IndependentJointPID", "PDGravity",
    "ComputedTorque", "ComplianceControl", "joint_stiffness", "DriveParameters",
    "TorqueToVoltage",
]

"""Adding a law = one module + one registry line (rlv_controller/README.md, "Adding your own law").

The test writes a small PD law to a module outside the workspace, registers it
by its import path and runs it through the in-process graph, then checks the
published torque against the PD law of the recorded state.
"""

from __future__ import annotations

import math

import numpy as np
from rotational import nominal_inertia_matrix

from rlv_controller import laws


def pd_torque(attitude, rate, command, kp, kd):
    """The PD law of the test module, written out: R^-1 by inverting R(alpha, beta)."""
    alpha, beta = attitude[0], attitude[1]
    sa, ca, tb, secb = math.sin(alpha), math.cos(alpha), math.tan(beta), 1.0 / math.cos(beta)
    kinematics = np.array([[-ca * tb, 1.0, -sa * tb], [sa, 0.0, -ca], [ca * secb, 0.0, sa * secb]])
    return -nominal_inertia_matrix() @ (kp * np.linalg.solve(kinematics, attitude - command)
                                        + kd * rate)


def test_registered_law_runs_in_the_graph(pd_law, domain_id):
    from rlv_sil.composed import run_graph
    kp, kd = 1.5, 3.0
    plant, data = run_graph(domain_id, plant={'duration_s': 2.0},
                            controller={'controller': pd_law, 'kp': kp, 'kd': kd})
    assert plant.finished and plant.exit_code == 0, plant.counters
    stamps = sorted(set(data.attitude) & set(data.body_rate) & set(data.command)
                    & set(data.torque_command))
    assert len(stamps) == 201, 'every step of the 2 s run reached the probe'
    torque = np.array([data.torque_command[stamp] for stamp in stamps])
    expected = np.array([pd_torque(data.attitude[stamp], data.body_rate[stamp],
                                   data.command[stamp], kp, kd) for stamp in stamps])
    np.testing.assert_allclose(torque, expected, rtol=1e-9, atol=1e-6)
    assert np.abs(torque).max() > 1e4, 'the law acted'


def test_controller_node_without_a_params_file_runs_the_tuned_default(ros_context):
    """No parameter file: CABFTSMC with its PARAMETERS defaults (the tuned set) and the
    reference vehicle's J0."""
    from rlv_controller.controller_node import ControllerNode
    node = ControllerNode(context=ros_context)
    try:
        assert type(node.law).NAME == laws.DEFAULT_LAW == 'cabftsmc'
        defaults = laws.validate_params(laws.law_class('cabftsmc'), {})
        assert node.law.params.keys() == defaults.keys()
        for name, value in defaults.items():
            assert np.array_equal(node.law.params[name], value), name
        assert np.array_equal(node.law.J0, nominal_inertia_matrix())
    finally:
        node.destroy_node()


def test_controller_choices_follow_the_registry_at_construction(pd_law, ros_context):
    from rclpy.parameter import Parameter

    from rlv_controller.controller_node import ControllerNode
    node = ControllerNode(context=ros_context, parameter_overrides=[
        Parameter('controller', value=pd_law)])
    try:
        assert type(node.law).__name__ == 'PDLaw'
        assert node.law.params == {'kp': 1.0, 'kd': 2.0}
    finally:
        node.destroy_node()

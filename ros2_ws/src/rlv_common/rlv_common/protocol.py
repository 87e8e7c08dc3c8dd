"""Names of the lockstep protocol, with no rclpy import (docs/design.md §4).

Roles of the graph, run states the plant reports in the ``state`` value of
its status, and process exit codes. ``contract`` and ``node_runtime``
re-export them; pure modules (the plant's stepper) import them from here.
"""

# The contract a controller under test speaks (docs/interface.md): bump it when a topic,
# type, frame, unit, stamp rule or QoS of the controller seat changes.
INTERFACE_VERSION = '1.1'

PLANT, GUIDANCE, CONTROLLER, RECORDER = 'plant', 'guidance', 'controller', 'recorder'
ALL_ROLES = (PLANT, GUIDANCE, CONTROLLER, RECORDER)
# A graph started node by node: the recorder is optional (it joins if it is up first).
REQUIRED_BY_DEFAULT = (PLANT, GUIDANCE, CONTROLLER)

# How the plant paces its steps: on the torque's arrival, or to the wall clock.
LOCKSTEP, REALTIME = 'lockstep', 'realtime'
MODES = (LOCKSTEP, REALTIME)

RUN_WAITING, RUN_RUNNING, RUN_DEGRADED = 'waiting', 'running', 'degraded'
RUN_FINISHED, RUN_ABORTED, RUN_INTERRUPTED = 'finished', 'aborted', 'interrupted'
FINAL_RUN_STATES = (RUN_FINISHED, RUN_ABORTED, RUN_INTERRUPTED)


# Every node process prints the Python stack of each thread to its log on this signal
# (faulthandler): the runner sends it to a stuck graph before it stops it.
STACK_DUMP_SIGNAL = 'SIGUSR1'

# History depth of the control-loop topics: a lockstep peer can fall this many
# steps behind without a drop; the recorder's flow-control window stays below it.
CONTROL_LOOP_DEPTH = 1000

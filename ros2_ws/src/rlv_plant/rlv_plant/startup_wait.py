"""Which peers the plant waits for before step 0, from what the graph shows (no rclpy).

docs/design.md §4 "Lockstep protocol", docs/interface.md "Start-up". The plant node reads
the graph (node names, the recorder's publisher, the controller seat's problems) and
``StartupWait.pending`` decides; ``rlv_plant.stepper.LockstepStepper.watchdog`` starts
stepping when nothing is pending.
"""

from __future__ import annotations

from typing import Callable

from rlv_common.protocol import CONTROLLER, PLANT, RECORDER

# A participant that was up first announces itself every 3 s (Fast DDS's default
# leaseDuration_announcementperiod): a newcomer may see it only that late (2 s missed a
# recorder started first in 1 of 5 starts).
DISCOVERY_SETTLE_S = 3.5
OPTIONAL_RECORDER_WAIT_S = 10.0


class StartupWait:
    """The plant's roster of the peers' readiness (``announce``: a role on
    /rlv/lockstep/ready) and what it waits for. ``active_roles``: the run's roles;
    ``seat_settle_s``: how long a controller that does not announce itself must look ready
    in the graph (rlv_common.controller_seat)."""

    def __init__(self, active_roles, created_wall_s: float, seat_settle_s: float):
        self.expected = {role for role in active_roles if role != PLANT}
        self.ready: set[str] = set()
        self.created_wall_s = created_wall_s
        self.seat_settle_s = seat_settle_s
        self.seat_ready_since_s: float | None = None

    def announce(self, role: str) -> None:
        self.ready.add(role)

    def missing(self) -> list[str]:
        """The required roles that have not announced themselves."""
        return sorted(self.expected - self.ready)

    def pending(self, now_s: float, node_names, recorder_seen: bool,
                seat_problems: Callable[[], list[str]], seat_taken: Callable[[], bool],
                unmatched: list[str]) -> tuple[list, list, list]:
        """(peers to wait for, unmatched endpoints, required peers absent from the graph).

        ``recorder_seen``: a recorder is in the graph; ``seat_problems()``: what keeps a
        contract-only controller from the seat; ``seat_taken()``: some node publishes the
        torque command. An optional recorder (started first, as one starts ``ros2 bag
        record`` first) is waited for too: for DISCOVERY_SETTLE_S, the time discovery needs
        to show it, and while it is in the graph but not ready, OPTIONAL_RECORDER_WAIT_S at
        most; so it joins the window and records from step 0. It is never named as missing.
        """
        required = self.missing()
        seat = []
        if CONTROLLER in required:
            seat = self.controller_seat(now_s, seat_problems())
            if not seat:
                required.remove(CONTROLLER)
        waiting = list(required)
        age_s = now_s - self.created_wall_s
        if (RECORDER not in self.expected and RECORDER not in self.ready
                and (age_s < DISCOVERY_SETTLE_S
                     or (recorder_seen and age_s < OPTIONAL_RECORDER_WAIT_S))):
            waiting.append(RECORDER)
        absent = [role for role in required if role not in node_names
                  and not (role == CONTROLLER and seat_taken())]
        return waiting, unmatched + seat, absent

    def controller_seat(self, now_s: float, problems: list[str]) -> list[str]:
        """[] once a controller that does not announce itself has been ready in the graph
        for ``seat_settle_s``, else what keeps it from the seat (docs/interface.md)."""
        if problems:
            self.seat_ready_since_s = None
            return [f'controller seat: {problem}' for problem in problems]
        if self.seat_ready_since_s is None:
            self.seat_ready_since_s = now_s
        if now_s - self.seat_ready_since_s < self.seat_settle_s:
            return ['controller seat: settling']
        return []

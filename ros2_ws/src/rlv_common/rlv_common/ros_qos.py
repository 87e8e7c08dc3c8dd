"""The rclpy profile of a contract ``Qos``: what a node hands to ``create_publisher`` and
``create_subscription`` (the contract itself imports no rclpy)."""

from __future__ import annotations

from functools import cache

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rlv_common.contract import Qos


@cache
def profile(qos: Qos) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy[qos.history.upper()], depth=qos.depth,
                      reliability=ReliabilityPolicy[qos.reliability.upper()],
                      durability=DurabilityPolicy[qos.durability.upper()])

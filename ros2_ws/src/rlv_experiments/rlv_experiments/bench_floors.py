"""What the graph is measured against: the transport floor and the in-process costs.

(a) the floor: the round trip of a two-process rclpy ping-pong with the project's QoS and
message type (Vector3Stamped; the echo is ``scripts/bench.sh --echo``); (e) the physics
floor: one plant, guidance, controller and recorder step in-process, without ROS.
``rlv_experiments.bench`` (``scripts/bench.sh``) reports them beside the graph's figures.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rlv_recording.bag_writer import BagWriter

from rlv_common import contract, ros_environment
from rlv_common.messages import vector3_stamped
from rlv_common.node_runtime import make_executor
from rlv_common.ros_qos import profile
from rlv_controller.laws import law_names, make_law
from rlv_experiments.bench_graph import percentile
from rlv_guidance.command_profile import load_profile, resolve_profile_path
from rlv_plant.plant_parameters import PARAMETERS, build_plant_model

PING_TOPIC = '/rlv_bench/ping'
PONG_TOPIC = '/rlv_bench/pong'


# ------------------------------------------------------------------ (a) floor
def echo_main() -> int:
    """Child process: answer every ping with a pong (same message)."""
    ros_environment.apply()
    rclpy.init()
    node = rclpy.create_node('bench_echo')
    publisher = node.create_publisher(contract.ATTITUDE.msg_type, PONG_TOPIC,
                                      profile(contract.ATTITUDE.qos))
    node.create_subscription(contract.ATTITUDE.msg_type, PING_TOPIC, publisher.publish,
                             profile(contract.ATTITUDE.qos))
    executor = make_executor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def measure_floor(round_trips: int, domain_id: int) -> dict:
    env = ros_environment.apply(dict(os.environ, ROS_DOMAIN_ID=str(domain_id)))
    echo = subprocess.Popen([sys.executable, '-m', 'rlv_experiments.bench', '--echo'], env=env)
    ros_environment.apply()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node('bench_ping', context=context)
    received = []
    try:
        publisher = node.create_publisher(contract.ATTITUDE.msg_type, PING_TOPIC,
                                          profile(contract.ATTITUDE.qos))
        node.create_subscription(contract.ATTITUDE.msg_type, PONG_TOPIC,
                                 lambda msg: received.append(time.perf_counter()),
                                 profile(contract.ATTITUDE.qos))
        executor = make_executor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 30
        while publisher.get_subscription_count() == 0 or node.count_publishers(PONG_TOPIC) == 0:
            if time.monotonic() > deadline:
                raise RuntimeError('ping-pong peer did not appear')
            executor.spin_once(timeout_sec=0.05)
        time.sleep(0.5)          # let the reverse direction match as well
        rtts = []
        warmup = max(50, round_trips // 10)
        for index in range(warmup + round_trips):
            count = len(received)
            sent = time.perf_counter()
            publisher.publish(vector3_stamped(index, (1.0, 2.0, 3.0)))
            while len(received) == count:
                executor.spin_once(timeout_sec=1.0)
                if time.perf_counter() - sent > 5.0:
                    raise RuntimeError('ping-pong reply lost')
            if index >= warmup:
                rtts.append((received[-1] - sent) * 1e3)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        echo.terminate()
        echo.wait(timeout=10)
    return {'floor_rtt_median_ms': statistics.median(rtts),
            'floor_rtt_p99_ms': percentile(rtts, 99), 'floor_round_trips': len(rtts)}


# ----------------------------------------------------------- (e) physics floor
def plant_step_ms(repeats: int, substeps: int, kernel: str) -> float:
    values = {spec.name: spec.default for spec in PARAMETERS}
    values.update(integration_substeps=substeps, disturbance_model='reference_sinusoid')
    values['kernel'] = kernel
    plant = build_plant_model(values)
    torque = np.array([1e4, -2e4, 5e3])
    plant.advance(0.0, 0.01, torque)            # the compiled path loads on its first step
    started = time.perf_counter()
    for step in range(1, repeats + 1):
        plant.advance(step * 0.01, 0.01, torque)
    return (time.perf_counter() - started) / repeats * 1e3


def kernel_load_s() -> float:
    """A fresh interpreter: import numba and load the cached plant kernel (start-up cost)."""
    code = ('import time; t = time.perf_counter(); from rlv_plant import kernel; kernel.load(); '
            'print(time.perf_counter() - t)')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            check=True)
    return float(result.stdout.strip())


def in_process_costs(repeats: int) -> dict:
    values = {spec.name: spec.default for spec in PARAMETERS}
    inertia = np.array(values['nominal_inertia_kgm2']).reshape(3, 3)
    result = {
        'plant_step_ms_100hz_python_10_substeps': plant_step_ms(repeats, 10, 'python'),
        'plant_step_ms_100hz_python': plant_step_ms(repeats, values['integration_substeps'],
                                                    'python'),
        'plant_step_ms_100hz': plant_step_ms(repeats, values['integration_substeps'],
                                             'compiled'),
        'kernel_load_s': kernel_load_s(),
    }
    result['guidance_command_ms'] = guidance_command_ms(repeats)
    result['recorder_write_ms_per_message'] = recorder_write_ms(repeats * 10)
    for name in law_names():
        law = make_law(name, {}, inertia, 0.01)
        started = time.perf_counter()
        for step in range(repeats):
            law.step(np.radians([2.0, 1.0, 5.0]), np.zeros(3), np.radians([10.0, 0.0, 20.0]))
        result[f'{name}_step_ms_100hz'] = (time.perf_counter() - started) / repeats * 1e3
    return result


def guidance_command_ms(repeats: int) -> float:
    """One guidance command: the profile's value at a step, CDR-packed."""
    profile = load_profile(resolve_profile_path('reference'))
    started = time.perf_counter()
    for step in range(repeats):
        contract.GUIDANCE_COMMAND.codec.encode(step * 10_000_000,
                                               *profile.command_at(step * 0.01).tolist())
    return (time.perf_counter() - started) / repeats * 1e3


def recorder_write_ms(repeats: int) -> float:
    """One message into the bag (the recorder's own work per message, no ROS)."""
    data = contract.ATTITUDE.codec.encode(0, 1.0, 2.0, 3.0)
    with tempfile.TemporaryDirectory(prefix='rlv_bench_bag_') as work:
        bag = BagWriter(os.path.join(work, 'bag'), lambda name, type_name: ([], ''), 'jazzy')
        record = bag.add_topic(contract.ATTITUDE.name, contract.ATTITUDE.type_name)
        started = time.perf_counter()
        for step in range(repeats):
            bag.write(record, data, step, step)
        elapsed = time.perf_counter() - started
        bag.close({})
    return elapsed / repeats * 1e3

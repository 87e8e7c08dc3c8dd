"""The graph's cost accounting without a graph: threads grouped by kind, a profile sample's
layer, the process groups, the start-up gate's roster."""

from __future__ import annotations

import pytest


def test_threads_are_grouped_by_kind_and_their_cpu_is_this_process():
    import threading
    import time

    from rlv_common.linux_workarounds import thread_cpu_seconds, thread_kind
    assert thread_kind('dds.udp.7412') == 'dds.udp' and thread_kind('dds.ev.3') == 'dds.ev'
    assert thread_kind('1234') == '1234'
    give_up = time.monotonic() + 10.0

    def spin():
        # Until this thread has had 0.3 s of CPU itself: a loaded machine gives less per
        # second of wall time, never less CPU than that.
        start = time.thread_time()
        while time.thread_time() - start < 0.3 and time.monotonic() < give_up:
            pass
    before = thread_cpu_seconds()
    worker = threading.Thread(target=spin)
    worker.start()
    worker.join()
    spin()                                              # the main thread spins too
    after = thread_cpu_seconds()
    assert after['main'] - before.get('main', 0.0) >= 0.1
    assert 'main' in after and all(seconds >= 0.0 for seconds in after.values())


def test_a_sample_goes_to_its_innermost_known_layer(tmp_path):
    from rlv_experiments.graph_profile import OTHER, layer_of, summarise
    python = '<module> (rlv_plant/plant_node.py:10);spin (rclpy/executors.py:5)'
    assert layer_of(python + ';_rclpy_pybind11.so!rclpy::EventsExecutor::spin;'
                    'librmw_fastrtps_cpp.so!rmw_take;libfastrtps.so!eprosima::fastrtps::'
                    'rtps::RTPSReader::take;libc.so.6!memcpy') == 'Fast DDS'
    assert layer_of(python + ';step (rlv_plant/stepper.py:3)') == (
        'our Python (nodes, stepping, law, plant, bag writer)')
    assert layer_of(python + ';libpython3.11.so!take_gil') == 'GIL hand-off'
    assert layer_of('libc.so.6!epoll_wait') == OTHER
    collapsed = tmp_path / 'plant.txt'
    collapsed.write_text(f'{python} 7\n{python};libpython3.11.so!take_gil 3\n')
    assert summarise(str(collapsed)) == {'rclpy Python (executor, callbacks)': 7,
                                         'GIL hand-off': 3}


def test_process_groups_are_roles_in_start_order():
    from rlv_common.params import ConfigurationError
    from rlv_sil.engines.processes import START_ORDER, process_group
    assert process_group(START_ORDER) == START_ORDER
    assert process_group(['plant', 'guidance']) == ('guidance', 'plant')
    assert process_group(['plant']) == ()
    with pytest.raises(ConfigurationError, match='unknown role'):
        process_group(['plant', 'planner'])


def test_a_recorder_matched_first_does_not_stand_in_for_an_unmatched_peer():
    from rlv_common import contract
    from rlv_common.lockstep import StartupGate

    class Writer:
        topic_name = contract.CLOCK.name

        def __init__(self, matched):
            self.matched = matched

        def get_subscription_count(self):
            return self.matched
    roles = (contract.PLANT, contract.GUIDANCE, contract.RECORDER)
    needed = contract.awaited_subscribers(contract.CLOCK, (contract.PLANT, contract.GUIDANCE))
    # The recorder's reader is matched, the guidance's not yet; the graph shows both.
    gate = StartupGate(contract.PLANT, roles, {contract.CLOCK: Writer(needed)}, {},
                       graph_readers=lambda name: {'recorder', 'guidance'})
    assert gate.unmatched() == [f'/clock has {needed}/{needed + 1} subscribers']
    gate = StartupGate(contract.PLANT, roles, {contract.CLOCK: Writer(needed + 1)}, {},
                       graph_readers=lambda name: {'recorder', 'guidance'})
    assert gate.unmatched() == []
    # A recorder the graph does not show yet is not waited for (it is optional).
    gate = StartupGate(contract.PLANT, roles, {contract.CLOCK: Writer(needed)}, {},
                       graph_readers=lambda name: {'guidance'})
    assert gate.unmatched() == []



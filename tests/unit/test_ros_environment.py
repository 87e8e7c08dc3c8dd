"""The wire stays on loopback (rlv_common.ros_environment, docs/interface.md "The wire:
loopback only"): the bench's Fast DDS profile binds 127.0.0.1 only, every process gets it
unless the user names a profile of their own, and the /proc reader of the graph tests finds
what a process binds."""

from __future__ import annotations

import filecmp
import os
import socket
import subprocess
import xml.etree.ElementTree as ElementTree

import pytest
from helpers import REPO_ROOT
from sockets import bound_sockets, off_loopback

from rlv_common import ros_environment
from rlv_common.ros_environment import PROFILE_VARIABLES, RANGE_VARIABLE

NS = {'dds': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
SOURCE_PROFILE = os.path.join(REPO_ROOT, 'ros2_ws', 'src', 'rlv_common',
                              ros_environment.PROFILE_NAME)


def installed_profile() -> str:
    path = ros_environment.bench_profile()
    assert path is not None, 'share/rlv_common/dds/loopback_only.xml is not installed'
    return path


def test_the_installed_profile_is_the_source_one():
    assert filecmp.cmp(installed_profile(), SOURCE_PROFILE, shallow=False)


def test_the_bench_profile_binds_and_discovers_on_loopback_only():
    root = ElementTree.parse(installed_profile()).getroot()
    transports = {t.findtext('dds:transport_id', namespaces=NS): t
                  for t in root.iterfind('.//dds:transport_descriptor', NS)}
    participants = [p for p in root.iterfind('.//dds:participant', NS)
                    if p.get('is_default_profile') == 'true']
    assert len(participants) == 1
    rtps = participants[0].find('dds:rtps', NS)
    assert rtps.findtext('dds:useBuiltinTransports', namespaces=NS) == 'false'
    used = [t.text for t in rtps.iterfind('dds:userTransports/dds:transport_id', NS)]
    assert sorted(used) == sorted(transports)
    kinds = {name: t.findtext('dds:type', namespaces=NS) for name, t in transports.items()}
    assert set(kinds.values()) == {'SHM', 'UDPv4'}, kinds
    for name, transport in transports.items():
        if kinds[name] == 'UDPv4':
            allowed = [address.text for address in
                       transport.iterfind('dds:interfaceWhiteList/dds:address', NS)]
            assert allowed == ['127.0.0.1'], name
    builtin = rtps.find('dds:builtin', NS)
    assert builtin.find('dds:metatrafficMulticastLocatorList', NS) is None
    for locators in ('metatrafficUnicastLocatorList', 'initialPeersList'):
        addresses = [a.text for a in builtin.iterfind(f'dds:{locators}//dds:address', NS)]
        assert addresses == ['127.0.0.1'], locators


def test_by_default_every_process_gets_the_bench_profile_and_its_range():
    profile = installed_profile()
    assert ros_environment.ros_environment({}) == {
        RANGE_VARIABLE: 'SYSTEM_DEFAULT', **{name: profile for name in PROFILE_VARIABLES}}
    # A stale range of the user's shell does not open the graph: the profile decides.
    opened = ros_environment.apply({RANGE_VARIABLE: 'SUBNET'})
    assert opened[RANGE_VARIABLE] == 'SYSTEM_DEFAULT'
    once = ros_environment.apply({})
    assert ros_environment.apply(dict(once)) == once


@pytest.mark.parametrize('variable', PROFILE_VARIABLES)
def test_a_users_own_profile_wins_with_their_range(variable):
    bench = installed_profile()
    mine = '/home/someone/dds/two_hosts.xml'
    environ = ros_environment.apply({**{name: bench for name in PROFILE_VARIABLES},
                                     variable: mine, RANGE_VARIABLE: 'SUBNET'})
    assert environ == {variable: mine, RANGE_VARIABLE: 'SUBNET'}
    # Their profile without a range of their own: rmw's localhost range.
    assert ros_environment.apply({variable: mine}) == {variable: mine,
                                                      RANGE_VARIABLE: 'LOCALHOST'}


def test_a_shell_that_sources_env_sh_has_the_bench_profile_and_its_range():
    shell = subprocess.run(
        ['bash', '-c', f'. {os.path.join(REPO_ROOT, "scripts", "env.sh")} && env'],
        env={'PATH': os.environ['PATH'], 'HOME': os.environ.get('HOME', '/tmp'),
             RANGE_VARIABLE: 'SUBNET'},
        capture_output=True, text=True, check=True, timeout=60)
    exported = dict(line.split('=', 1) for line in shell.stdout.splitlines() if '=' in line)
    for name, value in ros_environment.ros_environment({}).items():
        assert exported.get(name) == value, name


def test_the_proc_reader_finds_what_a_process_binds_and_flags_all_but_loopback():
    opened = []
    try:
        for family, address in ((socket.AF_INET, '127.0.0.1'), (socket.AF_INET, '0.0.0.0')):
            udp = socket.socket(family, socket.SOCK_DGRAM)
            udp.bind((address, 0))
            opened.append(udp)
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.bind(('127.0.0.1', 0))
        listener.listen()
        opened.append(listener)
        unbound = socket.socket(socket.AF_INET, socket.SOCK_STREAM)      # no address yet
        opened.append(unbound)
        outgoing = socket.create_connection(listener.getsockname())     # accepts nothing
        opened.append(outgoing)
        found = {(b.table, b.address, b.port) for b in bound_sockets(os.getpid())}
        wanted = {('udp', '127.0.0.1', opened[0].getsockname()[1]),
                  ('udp', '0.0.0.0', opened[1].getsockname()[1]),
                  ('tcp', '127.0.0.1', listener.getsockname()[1])}
        assert wanted <= found
        assert ('tcp', '127.0.0.1', outgoing.getsockname()[1]) not in found
        flagged = {(b.address, b.port) for b in off_loopback(bound_sockets(os.getpid()))}
        assert ('0.0.0.0', opened[1].getsockname()[1]) in flagged
        assert ('127.0.0.1', opened[0].getsockname()[1]) not in flagged
    finally:
        for each in opened:
            each.close()

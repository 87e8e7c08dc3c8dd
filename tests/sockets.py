"""The sockets a process holds, read from /proc (the wire tests, docs/reliability.md "The
wire: loopback only"): each of ``/proc/<pid>/net/{udp,udp6,tcp,tcp6}`` lists the sockets of
the process's network namespace by inode, and ``/proc/<pid>/fd`` names the inodes the
process holds. A UDP socket counts (every UDP socket of the table is bound: it receives what
is sent to its address), a TCP socket when it listens; an outgoing TCP connection (pip
fetching a wheel while bootstrap runs) has the interface's address but accepts nothing."""

from __future__ import annotations

import ipaddress
import os
import socket
from dataclasses import dataclass

TABLES = ('udp', 'udp6', 'tcp', 'tcp6')
LOOPBACK = (ipaddress.ip_address('127.0.0.1'), ipaddress.ip_address('::1'))
TCP_LISTEN = '0A'


@dataclass(frozen=True)
class Bound:
    pid: int
    table: str
    address: str
    port: int

    def __str__(self) -> str:
        return f'{self.table} {self.address}:{self.port} (pid {self.pid})'


def socket_inodes(pid: int) -> set[str]:
    inodes = set()
    try:
        descriptors = os.listdir(f'/proc/{pid}/fd')
    except OSError:     # the process ended
        return inodes
    for descriptor in descriptors:
        try:
            target = os.readlink(f'/proc/{pid}/fd/{descriptor}')
        except OSError:
            continue
        if target.startswith('socket:['):
            inodes.add(target[len('socket:['):-1])
    return inodes


def decode_address(hex_address: str) -> tuple[str, int]:
    """``0100007F:1B58`` -> ('127.0.0.1', 7000); IPv6 in the kernel's 4-word order."""
    host, port = hex_address.split(':')
    raw = bytes.fromhex(host)
    if len(raw) == 4:
        return socket.inet_ntop(socket.AF_INET, raw[::-1]), int(port, 16)
    words = b''.join(raw[i:i + 4][::-1] for i in range(0, 16, 4))
    return socket.inet_ntop(socket.AF_INET6, words), int(port, 16)


def bound_sockets(pid: int) -> list[Bound]:
    inodes = socket_inodes(pid)
    found = []
    for table in TABLES:
        try:
            with open(f'/proc/{pid}/net/{table}') as rows:
                next(rows)
                lines = rows.readlines()
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            local, state, inode = fields[1], fields[3], fields[9]
            if inode not in inodes or (table.startswith('tcp') and state != TCP_LISTEN):
                continue
            found.append(Bound(pid, table, *decode_address(local)))
    return found


def off_loopback(bound: list[Bound]) -> list[Bound]:
    """The sockets bound to anything but 127.0.0.1 / ::1 (0.0.0.0 and :: included)."""
    return [entry for entry in bound if ipaddress.ip_address(entry.address) not in LOOPBACK]


def descendants(pid: int) -> set[int]:
    """``pid`` and every process below it (from /proc/*/stat's parent ids)."""
    parents = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            stat = open(f'/proc/{entry}/stat').read()
        except OSError:
            continue
        parents[int(entry)] = int(stat.rsplit(')', 1)[1].split()[1])
    family, grew = {pid}, True
    while grew:
        below = {child for child, parent in parents.items() if parent in family}
        grew = not below <= family
        family |= below
    return family

"""Where a campaign's runs fly: a local Dask cluster, or one reached over TLS (or tcp://).

A Dask scheduler runs whatever a client submits, so ``scheduler_problem`` refuses, before any
connection, a plain ``tcp://`` scheduler off this host unless ``--insecure``; ``tls://`` needs
the CA, a certificate and its key (``security_of``). ``start_cluster`` gives the client and
its closer. docs/design.md §10; docs/campaigns.md, "One machine" and "A cluster".
"""

from __future__ import annotations

import ipaddress
import logging
import os


def scheduler_problem(args) -> str | None:
    """Why the cluster options may not be used (None: they may), decided before any
    connection: a Dask scheduler runs whatever a client submits, so off this host it is
    reached over TLS with certificates, never over plain tcp:// unless --insecure."""
    tls_files = (args.tls_ca, args.tls_cert, args.tls_key)
    if not args.scheduler:
        if any(tls_files) or args.insecure:
            return '--tls-ca, --tls-cert, --tls-key and --insecure go with --scheduler'
        return None
    scheme, separator, rest = args.scheduler.partition('://')
    if not separator:
        scheme, rest = 'tcp', args.scheduler       # Dask's default protocol
    host = rest.rsplit(':', 1)[0].strip('[]') if ':' in rest else rest
    if scheme == 'tls':
        if not all(tls_files):
            return 'a tls:// scheduler needs --tls-ca, --tls-cert and --tls-key'
        missing = [path for path in tls_files if not os.path.isfile(path)]
        if missing:
            return f'TLS file not found: {missing[0]}'
        return None
    if scheme != 'tcp':
        return f'--scheduler {args.scheduler}: use tls://HOST:PORT (or tcp:// on loopback)'
    if any(tls_files):
        return '--tls-ca, --tls-cert and --tls-key need a tls:// scheduler address'
    try:
        loopback = host == 'localhost' or ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback and not args.insecure:
        return (f'--scheduler {args.scheduler}: plain tcp:// to a host other than this one '
                f'lets anyone who reaches it run code on the workers; use tls:// with '
                f'--tls-ca/--tls-cert/--tls-key, or add --insecure')
    return None


def security_of(args):
    """Dask's Security for a tls:// scheduler (None otherwise)."""
    if not (args.scheduler or '').startswith('tls://'):
        return None
    from distributed.security import Security
    return Security(tls_ca_file=args.tls_ca, tls_client_cert=args.tls_cert,
                    tls_client_key=args.tls_key, require_encryption=True)


def start_cluster(args):
    """(client, closer): a local cluster on 127.0.0.1 or the --scheduler given."""
    # Dask takes seconds to import: not before the options and the spec were checked.
    from distributed import Client, LocalCluster
    if args.scheduler:
        try:
            client = Client(args.scheduler, timeout='20s', security=security_of(args))
        except (OSError, TimeoutError) as error:
            raise ConnectionError(f'cannot reach the Dask scheduler {args.scheduler} '
                                  f'({error})') from None
        return client, lambda: client.close(timeout=10)
    workers = args.workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host='127.0.0.1', dashboard_address=None,
                           silence_logs=logging.ERROR)
    client = Client(cluster)

    def close():
        # Bounded: a worker still stopping its graph must not hold the campaign's exit.
        client.close(timeout=10)
        cluster.close(timeout=20)
    return client, close

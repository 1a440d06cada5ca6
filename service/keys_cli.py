"""`fiiray keys create|list|revoke`: the farm's API keys, in its data folder.

These act on the data folder's key file directly, not through the API: keys are an operator's
business on the machine that holds the farm's data, they need no admin key sent over the
network, they work while the service is down, and a running service sees each change on its
next request (service/keys.py).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from fiiray.service.keys import TOKEN_NAME, KeyCommandError, KeyStore, Role


def add_parser(sub: argparse._SubParsersAction) -> None:
    k = sub.add_parser("keys", help="create, list and revoke the farm's API keys")
    k.add_argument(
        "--data", type=Path, help="data folder (default: $FIIRAY_DATA_DIR or ./fiiray-data)"
    )
    actions = k.add_subparsers(dest="action", required=True, metavar="ACTION")
    create = actions.add_parser("create", help="make a key and print it (once)")
    create.add_argument("--name", required=True, help="who it is for; jobs show it as owner")
    create.add_argument(
        "--role",
        required=True,
        choices=[r.value for r in Role],
        help="admin: everything; submit: upload, submit, steer its own jobs, read; "
        "read: GET only; worker: what `fiiray worker` fetches",
    )
    actions.add_parser("list", help="the keys' names, roles and creation times")
    revoke = actions.add_parser("revoke", help="refuse a key from now on")
    revoke.add_argument("name")
    k.set_defaults(func=cmd_keys)


def _store(data: Path | None) -> KeyStore:
    from fiiray.service.settings import ServiceSettings

    settings = ServiceSettings(**({} if data is None else {"data_dir": data}))
    return KeyStore(settings.keys_file())


def cmd_keys(args: argparse.Namespace) -> int:
    from fiiray.cli_errors import CliError

    store = _store(args.data)
    try:
        if args.action == "create":
            key = store.create(args.name, Role(args.role))
            # The key alone on stdout, so that `KEY=$(fiiray keys create ...)` takes it.
            print(key, flush=True)
            print(
                f"fiiray: key '{args.name}' ({args.role}) created; it is shown only now",
                file=sys.stderr,
            )
        elif args.action == "revoke":
            store.revoke(args.name)
            print(f"fiiray: key '{args.name}' revoked")
        else:
            print(f"{'NAME':<24} {'ROLE':<8} CREATED (UTC)")
            print(f"{TOKEN_NAME:<24} {'admin':<8} the farm's token (FIIRAY_API_TOKEN or api-token)")
            for record in store.records():
                created = time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(record.created_at))
                print(f"{record.name:<24} {record.role:<8} {created}")
    except KeyCommandError as e:
        raise CliError(str(e)) from None
    return 0

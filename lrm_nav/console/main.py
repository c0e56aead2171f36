"""``lrm_console``: the dispatch console. Serves the page and the JSON API (docs/INTERFACES.md, "Dispatch
console") from this machine, and talks to the running stack over DDS like any other node: goals through the
mission runner's ``navigate_to_pose``, stops on ``/lrm/estop``, nothing to a velocity topic.

Bound to 127.0.0.1 by default; a LAN address (``--host``) only with a token configured (``--token`` or
LRM_CONSOLE_TOKEN). Without one on localhost, a token is made and printed: staff sign in with it."""

from __future__ import annotations

import argparse
import ipaddress
import os
import secrets
import sys
from pathlib import Path

TOKEN_ENV = "LRM_CONSOLE_TOKEN"
MIN_TOKEN = 12  # characters: a token shorter than this is refused


def default_db() -> Path:
    state = Path(os.environ.get("XDG_STATE_HOME") or Path.home() / ".local" / "state")
    return state / "lrm_nav" / "console.sqlite"


def loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def choose_token(host: str, given: str | None) -> tuple[str | None, str]:
    """(token, why not): the configured token, or one made for a loopback-only console; None with the reason
    where the console must not start (a LAN address without a configured token, or a short token)."""
    if given:
        if len(given) < MIN_TOKEN:
            return None, f"the token must be at least {MIN_TOKEN} characters"
        return given, ""
    if not loopback(host):
        return None, (f"--host {host} serves the console beyond this machine: configure a token "
                      f"(--token or {TOKEN_ENV}) first")
    return secrets.token_urlsafe(16), ""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1: this machine)")
    parser.add_argument("--port", type=int, default=8080)
    parser.add_argument("--token", default=os.environ.get(TOKEN_ENV),
                        help=f"staff token (default ${TOKEN_ENV}; made and printed when neither is set on localhost)")
    parser.add_argument("--db", default=None, help=f"the SQLite history (default {default_db()})")
    parser.add_argument("--site", default=None, help="the site layout YAML (default the package's field_hospital.yaml)")
    parser.add_argument("--pose-topic", default="/lrm/pose")
    parser.add_argument("--world-frame", default="map")
    parser.add_argument("--board-seconds", type=float, default=None, help="the wait at a pickup (s)")
    parser.add_argument("--rate", type=float, default=None, help="the page's full updates per second (default 5)")
    args = parser.parse_args(argv)

    token, why = choose_token(args.host, args.token)
    if token is None:
        print(f"lrm_console: {why}", file=sys.stderr)
        return 2
    if not args.token:
        print(f"lrm_console: staff token for this run: {token}", flush=True)

    import uvicorn

    from lrm_nav.console.app import LIVE_RATE_HZ, create_app
    from lrm_nav.console.dispatcher import DispatchSettings, Dispatcher
    from lrm_nav.console.ros_link import StackLink
    from lrm_nav.console.site import Site
    from lrm_nav.console.store import TransportStore
    from lrm_nav.io.spin import BackgroundNode
    from lrm_nav.sim.world_files import load_layout

    site = Site(load_layout(args.site))
    store = TransportStore(args.db or default_db())
    from lrm_nav.orchestration.bringup import enclave_args

    # Under SROS2 (ROS_SECURITY_ENABLE=true) the console runs as its enclave of config/sros2_policy.xml.
    enclave = enclave_args("lrm_console", os.environ)
    harness = BackgroundNode("lrm_console", args=["--ros-args", *enclave] if enclave else None)
    say = lambda text: print(text, flush=True)  # noqa: E731
    def pressed(value=None):  # whether this console's stop is out on /lrm/estop, across restarts
        if value is not None:
            store.flag("estop_pressed", "1" if value else "")
        return store.flag("estop_pressed") == "1"

    link = StackLink(harness.node, site, args.pose_topic, args.world_frame, say=say, pressed=pressed)
    settings = DispatchSettings() if args.board_seconds is None else DispatchSettings(board_s=args.board_seconds)
    dispatcher = Dispatcher(store, site, link.drive, link.where, held=lambda: "emergency stop" if link.latched() else "",
                            ready=link.ready, settings=settings, say=say)

    def on_stop():
        active = store.active()
        if active is not None:
            store.count(active.id, safety_stops=1)

    def on_contacts(new):
        active = store.active()
        if active is not None:
            store.count(active.id, contacts=new)

    link.on_protective_stop, link.on_contacts = on_stop, on_contacts
    # On loopback the console answers its own names only (no DNS rebinding from a page elsewhere).
    hosts = ["127.0.0.1", "localhost"] if loopback(args.host) else None
    app = create_app(store, site, link, token, dispatcher, live_rate_hz=args.rate or LIVE_RATE_HZ,
                     allowed_hosts=hosts)
    dispatcher.start()
    print(f"lrm_console: http://{args.host}:{args.port}/ (history {store.path})", flush=True)
    try:
        uvicorn.run(app, host=args.host, port=args.port, log_level="warning", ws="websockets-sansio")
    finally:
        dispatcher.close()
        harness.close()
        store.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The SROS2 access-control policy of the stack (``config/sros2_policy.xml``), generated from the executable
registry (``lrm_nav.executables``) as docs/INTERFACES.md is, so the two cannot drift.

Each executable is an enclave ``/lrm_nav/<name>`` whose node may publish exactly the topics it publishes,
subscribe exactly those it subscribes to (camera namespaces and topic parameters as the shipped config
gives them) and answer its own services, plus what every managed rclpy node needs (``/rosout``,
``/parameter_events``, ``/diagnostics``, its parameter and lifecycle services). So only ``safety_monitor``
may publish ``/cmd_vel``, only ``mppi_controller`` ``/cmd_vel_nav``, and only the nodes named in
``ESTOP_PUBLISHERS`` ``/lrm/estop``. Enforced by DDS-Security on a ROS 2 install built with it
(``scripts/sros2_keystore`` makes the keystore and enclaves); the Fast DDS of the PyPI wheels has
DDS-Security off, so there it is a file that is generated and tested, not enforced.

``python -m lrm_nav.tools.sros2_policy`` writes the file; ``--check`` fails when it is out of date.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from xml.sax.saxutils import escape

from lrm_nav.core.settings import to_flat
from lrm_nav.executables import EXECUTABLES, SERVICES, enclave, settings_class, topics_of
# The source tree's copy (what is committed and installed), not an installed one.
POLICY = Path(__file__).resolve().parents[2] / "config" / "sros2_policy.xml"
# Nodes outside the registry that the policy lets in: who may press the emergency stop (a nurse's button
# node, the passenger's switch) and clear it, and the bring-up's own node (missions and lifecycle; it
# neither drives nor stops the chair).
# The dispatch console (lrm_console): goals as the bring-up sends them, the stop and its reset, and what
# its page shows; never a velocity.
CONSOLE = "lrm_console"
ESTOP_PUBLISHERS = ("estop_button", CONSOLE)
BRINGUP = "lrm_bringup"
# What every managed rclpy node of ours publishes, subscribes and answers besides its own interfaces.
COMMON_PUBLISH = ("/rosout", "/parameter_events", "/diagnostics")  # and /<node>/transition_event: the registry
COMMON_SUBSCRIBE = ("/parameter_events", "/clock")
COMMON_REPLY = ("~/describe_parameters", "~/get_parameter_types", "~/get_parameters", "~/list_parameters",
                "~/set_parameters", "~/set_parameters_atomically", "~/get_type_description", "~/change_state",
                "~/get_available_states", "~/get_available_transitions", "~/get_state", "~/get_transition_graph")
LIFECYCLE_SERVICES = ("change_state", "get_state")


def node_rules(executable: str) -> dict:
    """{"publish": [...], "subscribe": [...], "reply": [...], "request": [...]} for ``executable`` with its
    shipped parameters; the bag's own topics (bag_replay) are left to the deployment's policy."""
    from lrm_nav.io.config import load_settings

    values = to_flat(load_settings(settings_class(executable), executable))
    rules = {"publish": set(COMMON_PUBLISH), "subscribe": set(COMMON_SUBSCRIBE), "reply": set(COMMON_REPLY),
             "request": set()}
    for name, topic in topics_of(executable, values):
        rules["publish" if topic.direction == "out" else "subscribe"].add(name)
    rules["reply"].update(s.name for s in SERVICES.get(executable, ()))
    return {kind: sorted(names) for kind, names in rules.items()}


def extra_rules() -> dict:
    """The nodes outside the registry: the emergency-stop buttons, the bring-up's harness and the console."""
    button = {"publish": sorted({"/rosout", "/parameter_events", "/lrm/estop"}), "subscribe": ["/parameter_events"],
              "reply": [], "request": ["/lrm/estop/reset"]}
    lifecycle = sorted(f"/{name}/{service}" for name in EXECUTABLES for service in LIFECYCLE_SERVICES)
    navigate = [s.name for s in SERVICES["mppi_controller"]]
    bringup = {"publish": sorted({"/rosout", "/parameter_events", "/goal_pose"}),
               "subscribe": sorted({"/parameter_events", "/lrm/mission/status", "/lrm/pose", "/lrm/sim/truth",
                                    "/odom", "/lrm/safety/state", "/lrm/sim/contacts", "/lrm/sim/contacts_by",
                                    "/lrm/sim/clearance", "/navigate_to_pose/_action/feedback",
                                    "/navigate_to_pose/_action/status"}),
               "reply": [], "request": sorted(lifecycle + navigate)}
    console = {"publish": sorted({"/rosout", "/parameter_events", "/goal_pose", "/lrm/estop"}),
               "subscribe": sorted({"/parameter_events", "/lrm/mission/status", "/lrm/pose", "/lrm/sim/truth",
                                    "/lrm/safety/state", "/lrm/sim/contacts_by", "/lrm/route", "/lrm/mppi/plan",
                                    "/lrm/risk/fused", "/lrm/risk/dynamic", "/navigate_to_pose/_action/feedback",
                                    "/navigate_to_pose/_action/status"}),
               "reply": [], "request": sorted(navigate + ["/lrm/estop/reset"])}
    return {**{name: button for name in ESTOP_PUBLISHERS}, BRINGUP: bringup, CONSOLE: console}  # console last


def all_rules() -> dict:
    """{node name: rules} of every enclave in the policy."""
    return {**{name: node_rules(name) for name in EXECUTABLES}, **extra_rules()}


def render() -> str:
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<!-- Generated by `python -m lrm_nav.tools.sros2_policy` from lrm_nav/executables.py: do not edit. -->",
             '<policy version="0.2.0">', "  <enclaves>"]
    for node, rules in all_rules().items():
        lines += [f'    <enclave path="{enclave(node)}">', "      <profiles>", f'        <profile ns="/" node="{node}">']
        for kind, tag, group in (("publish", "topic", "topics"), ("subscribe", "topic", "topics"),
                                 ("reply", "service", "services"), ("request", "service", "services")):
            if rules[kind]:
                lines.append(f'          <{group} {kind}="ALLOW">')
                lines += [f"            <{tag}>{escape(n)}</{tag}>" for n in rules[kind]]
                lines.append(f"          </{group}>")
        lines += ["        </profile>", "      </profiles>", "    </enclave>"]
    lines += ["  </enclaves>", "</policy>"]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if config/sros2_policy.xml is out of date")
    args = parser.parse_args(argv)
    from lrm_nav.tools.interfaces_doc import write_or_check

    return write_or_check(POLICY, render(), args.check, "python -m lrm_nav.tools.sros2_policy")


if __name__ == "__main__":
    raise SystemExit(main())

"""Which DDS domain to join and how to discover peers, from the environment ROS 2 reads.

ROS_DOMAIN_ID picks the domain. Unless the user brings a CYCLONEDDS_URI of their own, the
participant gets the configuration rmw_cyclonedds builds for ROS_AUTOMATIC_DISCOVERY_RANGE:
LOCALHOST (our default, also what ROS_LOCALHOST_ONLY=1 means) pins traffic to the loopback
interface with multicast off and 127.0.0.1 as the unicast peer; SUBNET leaves Cyclone's defaults
(multicast on the chosen interface). ROS_STATIC_PEERS (';'-separated hosts) are added as
unicast peers in both cases; with LOCALHOST they also lift the loopback pin so they can be reached.
"""

from __future__ import annotations

import os
from xml.sax.saxutils import quoteattr

MAX_DOMAIN_ID = 232  # RTPS port arithmetic leaves no room above (as rcl checks)
MAX_PARTICIPANTS_PER_HOST = 32


def domain_id() -> int:
    """ROS_DOMAIN_ID, 0 when unset."""
    raw = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not raw:
        return 0
    try:
        value = int(raw)
    except ValueError:
        raise ValueError(f"ROS_DOMAIN_ID={raw!r} is not an integer") from None
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise ValueError(f"ROS_DOMAIN_ID={value} is outside 0..{MAX_DOMAIN_ID}")
    return value


def discovery_range() -> str:
    """LOCALHOST, SUBNET or OFF, as ROS 2 Jazzy reads it."""
    if os.environ.get("ROS_LOCALHOST_ONLY", "") == "1":
        return "LOCALHOST"
    value = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").strip().upper() or "LOCALHOST"
    if value not in ("LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT"):
        raise ValueError(
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={value!r}: expected LOCALHOST, SUBNET, OFF "
            "or SYSTEM_DEFAULT"
        )
    return "SUBNET" if value == "SYSTEM_DEFAULT" else value


def static_peers() -> list[str]:
    return [p.strip() for p in os.environ.get("ROS_STATIC_PEERS", "").split(";") if p.strip()]


def cyclone_config() -> str | None:
    """The Cyclone XML for our domain, or None when CYCLONEDDS_URI is set (Cyclone reads it)."""
    if os.environ.get("CYCLONEDDS_URI", "").strip():
        return None
    scope = discovery_range()
    peers = static_peers()
    general = ""
    peer_list = list(peers)
    if scope == "LOCALHOST":
        peer_list.insert(0, "127.0.0.1")
        general = "<AllowMulticast>false</AllowMulticast>"
        if not peers:
            general = (
                '<Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>' + general
            )
    elif scope == "OFF":
        # No automatic discovery: only the static peers (if any) are contacted.
        general = "<AllowMulticast>false</AllowMulticast>"
    elif peers:
        general = "<AllowMulticast>spdp</AllowMulticast>"
    discovery = (
        "<ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{MAX_PARTICIPANTS_PER_HOST}</MaxAutoParticipantIndex>"
    )
    if peer_list:
        discovery += "<Peers>" + "".join(
            f"<Peer address={quoteattr(p)}/>" for p in peer_list
        ) + "</Peers>"
    return (
        '<CycloneDDS><Domain Id="any">'
        f"<General>{general}</General>"
        f"<Discovery>{discovery}</Discovery>"
        "</Domain></CycloneDDS>"
    )

"""The network defaults of the demo, compose-eval and pacts-ros: loopback, domain 42, unless
the user chose."""

from ros2_verbs.discovery import DEFAULT_DOMAIN_ID, use_safe_defaults


def test_unset_discovery_becomes_loopback_on_a_domain_other_than_0():
    environ: dict[str, str] = {}
    use_safe_defaults(environ)
    assert environ == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                       "ROS_DOMAIN_ID": DEFAULT_DOMAIN_ID}
    assert DEFAULT_DOMAIN_ID != "0"


def test_what_the_user_set_is_kept():
    environ = {"ROS_DOMAIN_ID": "0", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    use_safe_defaults(environ)
    assert environ == {"ROS_DOMAIN_ID": "0", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}

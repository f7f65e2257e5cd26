"""Nothing of this project listens on every interface, and udp_multicast never leaves the host:
the GCS endpoint refuses the wildcard address, and the CAN transport refuses a udp_multicast
hop limit other than 0 (before it even looks for the private network namespace)."""

from __future__ import annotations

import pytest

from hil.gcs.endpoint import _source_address, parse_url
from hil.transports.can_link import CanTransport, TransportError


@pytest.mark.parametrize("url", ["udpin:0.0.0.0:14550", "udpout:0.0.0.0:14550",
                                 "udpin:[::]:14550", "udp:*:14550"])
def test_the_gcs_endpoint_refuses_the_wildcard_address(url):
    with pytest.raises(ValueError, match="wildcard"):
        parse_url(url)


def test_the_gcs_endpoint_takes_a_named_address():
    assert parse_url("udpout:127.0.0.1:14550") == ("udpout", "127.0.0.1", 14550)
    assert parse_url("udp:127.0.0.1:14551") == ("udpin", "127.0.0.1", 14551)


def test_a_udpout_socket_binds_the_address_its_route_leaves_from():
    assert _source_address("127.0.0.1", 14550) == "127.0.0.1"


@pytest.mark.parametrize("hop", [1, 32, "1"])
def test_udp_multicast_refuses_a_hop_limit_that_routes_off_the_host(hop):
    with pytest.raises(TransportError, match="hop_limit"):
        CanTransport("udp_multicast", "239.74.163.2", hop_limit=hop)

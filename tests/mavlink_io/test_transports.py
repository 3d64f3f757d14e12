"""Connection strings, and one suite that every socket transport passes over loopback."""

import threading
import time

import pytest

from mavlink_io.errors import ConnectionStringError, TransportError
from mavlink_io.transports import (
    Endpoint,
    Fanout,
    TcpClient,
    TcpServer,
    UdpIn,
    UdpOut,
    open_transport,
    parse_connection,
)


@pytest.mark.parametrize(
    "text,expected",
    [
        ("udpin:0.0.0.0:14550", Endpoint("udpin", "0.0.0.0", 14550)),
        ("udp:127.0.0.1:14550", Endpoint("udpin", "127.0.0.1", 14550)),
        ("udpin::14550", Endpoint("udpin", "0.0.0.0", 14550)),
        ("udpout:127.0.0.1:14551", Endpoint("udpout", "127.0.0.1", 14551)),
        ("tcp:127.0.0.1:5760", Endpoint("tcp", "127.0.0.1", 5760)),
        ("tcpin:0.0.0.0:5763", Endpoint("tcpin", "0.0.0.0", 5763)),
        ("/dev/ttyUSB0:57600", Endpoint("serial", device="/dev/ttyUSB0", baud=57600)),
        ("/dev/ttyACM0,115200", Endpoint("serial", device="/dev/ttyACM0", baud=115200)),
        (
            "/dev/serial/by-id/usb-Hex_ProfiCNC_CubeOrange-if00",
            Endpoint("serial", device="/dev/serial/by-id/usb-Hex_ProfiCNC_CubeOrange-if00"),
        ),
    ],
)
def test_parse_connection(text, expected):
    assert parse_connection(text) == expected


def test_udp_means_udpout_for_outputs():
    assert parse_connection("udp:127.0.0.1:14550", udp="udpout").kind == "udpout"


@pytest.mark.parametrize(
    "text",
    [
        "",
        "14550",
        "http://x:1",
        "tcp:127.0.0.1",
        "tcp:127.0.0.1:x",
        "tcp::5760",
        "udpout:1.2.3.4:70000",
        "/dev/ttyUSB0:fast",
    ],
)
def test_bad_connection_strings(text):
    with pytest.raises(ConnectionStringError) as info:
        parse_connection(text)
    assert info.value.exit_code == 2 and repr(text) in str(info.value)


def collect(transport, want, timeout_s=2.0):
    got, end = b"", time.monotonic() + timeout_s
    while len(got) < len(want) and time.monotonic() < end:
        got += b"".join(d for d, _ in transport.receive(0.05))
    return got


def udp_pair():
    server = UdpIn("127.0.0.1", 0)
    client = UdpOut(*server.address)
    return server, client


def tcp_pair():
    server = TcpServer("127.0.0.1", 0)
    client = TcpClient(*server.address)
    return server, client


def tcp_via_open():
    server = open_transport("tcpin:127.0.0.1:0")
    client = open_transport(f"tcp:127.0.0.1:{server.address[1]}")
    return server, client


@pytest.mark.parametrize("make", [udp_pair, tcp_pair, tcp_via_open])
def test_transport_suite_both_directions(make):
    server, client = make()
    try:
        client.send(b"hello")
        got = []
        end = time.monotonic() + 2
        while not got and time.monotonic() < end:
            got = server.receive(0.05)
        assert got and got[0][0] == b"hello" and got[0][1] is not None
        server.send(b"world" * 1000)
        assert collect(client, b"world" * 1000) == b"world" * 1000
        assert server.receive(0.0) == []
    finally:
        client.close()
        server.close()


def test_fanout_receives_from_any():
    a, b = UdpIn("127.0.0.1", 0), UdpIn("127.0.0.1", 0)
    fan = Fanout([a, b])
    with UdpOut(*a.address) as ta, UdpOut(*b.address) as tb:
        ta.send(b"1")
        tb.send(b"2")
        got, end = set(), time.monotonic() + 2
        while len(got) < 2 and time.monotonic() < end:
            got |= {d for d, _ in fan.receive(0.05)}
        assert got == {b"1", b"2"}
    fan.close()


def test_errors_name_the_endpoint():
    server = TcpServer("127.0.0.1", 0)
    port = server.address[1]
    with pytest.raises(TransportError, match=f"tcpin:127.0.0.1:{port}"):
        TcpServer("127.0.0.1", port)
    server.close()
    with pytest.raises(TransportError, match=f"tcp:127.0.0.1:{port}"):
        TcpClient("127.0.0.1", port, connect_timeout_s=0.3)


def test_a_tcp_client_waits_for_a_vehicle_that_is_still_starting():
    """SITL listens a moment after its launcher returns: a refused connection is tried again."""
    probe = TcpServer("127.0.0.1", 0)
    port = probe.address[1]
    probe.close()
    servers = []
    starter = threading.Timer(0.4, lambda: servers.append(TcpServer("127.0.0.1", port)))
    starter.start()
    t0 = time.monotonic()
    client = TcpClient("127.0.0.1", port)
    assert 0.3 < time.monotonic() - t0 < 3.0
    starter.join()
    client.close()
    servers[0].close()


def test_serial_without_pyserial_is_a_clear_error():
    try:
        import serial  # noqa: F401
    except ImportError:
        with pytest.raises(TransportError, match="pyserial"):
            open_transport("/dev/ttyUSB0:57600")
    else:
        with pytest.raises(TransportError, match="/dev/nonexistent-tty"):
            open_transport("/dev/nonexistent-tty:57600")

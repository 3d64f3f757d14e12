"""Thin byte transports named by MAVProxy-style connection strings.

    udpin:HOST:PORT   listen for UDP; replies go to every peer heard (udp:HOST:PORT too)
    udpout:HOST:PORT  send UDP to HOST:PORT; replies come back to our ephemeral port
    tcp:HOST:PORT     TCP client (SITL's tcp:127.0.0.1:5760)
    tcpin:HOST:PORT   TCP server; every accepted client is a peer
    /dev/ttyUSB0:57600 or /dev/ttyUSB0,57600   serial (needs pyserial)

Every transport has `send(data)` (to all its peers), `receive(timeout_s) -> [(data, origin)]`
and `close()`. `origin` names the peer (an address), so a link can tell vehicles apart
by where their bytes came from as well as by sysid. `Fanout` joins several transports.
"""

from __future__ import annotations

import selectors
import socket
import time
from collections.abc import Hashable, Sequence
from dataclasses import dataclass

from mavlink_io.errors import ConnectionStringError, TransportError

Packet = tuple[bytes, Hashable]


@dataclass(frozen=True)
class Endpoint:
    kind: str  # udpin, udpout, tcp, tcpin, serial
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 57600


_RECONNECT_S = 0.1  # between tries of a refused TCP connection
_ALIASES = {"udpin": "udpin", "udpout": "udpout", "tcp": "tcp", "tcpin": "tcpin"}


def parse_connection(text: str, *, udp: str = "udpin") -> Endpoint:
    """An `Endpoint` from a connection string; ConnectionStringError names what is wrong.

    `udp:` means `udp` ("udpin" for a --master, "udpout" for an --out, as in MAVProxy)."""
    s = text.strip()
    if s.startswith("/") or s.upper().startswith("COM") or s.startswith("serial:"):
        dev = s[len("serial:") :] if s.startswith("serial:") else s
        for sep in (",", ":"):
            if sep in dev:
                dev, _, baud_text = dev.rpartition(sep)
                try:
                    baud = int(baud_text)
                except ValueError:
                    raise ConnectionStringError(
                        f"connection {text!r}: baud rate {baud_text!r} is not a number"
                    ) from None
                return Endpoint("serial", device=dev, baud=baud)
        return Endpoint("serial", device=dev)
    scheme, sep, rest = s.partition(":")
    kind = udp if scheme.lower() == "udp" else _ALIASES.get(scheme.lower())
    if not sep or kind is None:
        raise ConnectionStringError(
            f"connection {text!r}: expected udpin:, udpout:, udp:, tcp:, tcpin:HOST:PORT or /dev/PORT:BAUD"
        )
    host, sep, port_text = rest.rpartition(":")
    if not sep:
        host, port_text = "", rest
    try:
        port = int(port_text)
    except ValueError:
        raise ConnectionStringError(f"connection {text!r}: port {port_text!r} is not a number") from None
    if not 0 <= port <= 65535:
        raise ConnectionStringError(f"connection {text!r}: port {port} out of range")
    if kind in ("udpout", "tcp") and not host:
        raise ConnectionStringError(f"connection {text!r}: {kind} needs a host")
    return Endpoint(kind, host or "0.0.0.0", port)


class _Base:
    """Select-based receive over the sockets a transport owns."""

    def __init__(self) -> None:
        self._sel = selectors.DefaultSelector()

    def _register(self, fileobj) -> None:
        self._sel.register(fileobj, selectors.EVENT_READ)

    def _unregister(self, fileobj) -> None:
        try:
            self._sel.unregister(fileobj)
        except (KeyError, ValueError):
            pass

    def _on_readable(self, fileobj) -> list[Packet]:
        raise NotImplementedError

    def fileobjs(self) -> list:
        return [key.fileobj for key in self._sel.get_map().values()]

    def receive(self, timeout_s: float) -> list[Packet]:
        out: list[Packet] = []
        for key, _ in self._sel.select(max(0.0, timeout_s)):
            out += self._on_readable(key.fileobj)
        return out

    def close(self) -> None:
        for f in self.fileobjs():
            self._unregister(f)
            f.close()
        self._sel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _stream_read(sock: socket.socket) -> bytes | None:
    """What a readable stream socket holds: None if nothing after all, b"" once it closed or failed."""
    try:
        return sock.recv(65536)
    except (BlockingIOError, InterruptedError):
        return None
    except OSError:
        return b""


def _bound(kind: int, scheme: str, host: str, port: int) -> socket.socket:
    """A non-blocking socket bound to `host:port` (TransportError naming the endpoint)."""
    sock = socket.socket(socket.AF_INET, kind)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as e:
        sock.close()
        raise TransportError(f"{scheme}:{host}:{port}: {e.strerror}") from None
    sock.setblocking(False)
    return sock


class UdpIn(_Base):
    """Bound UDP socket; sends to every peer it has heard from."""

    def __init__(self, host: str, port: int):
        super().__init__()
        self.sock = _bound(socket.SOCK_DGRAM, "udpin", host, port)
        self.peers: list[tuple[str, int]] = []
        self._register(self.sock)

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def send(self, data: bytes) -> None:
        for peer in self.peers:
            try:
                self.sock.sendto(data, peer)
            except OSError:
                pass

    def _on_readable(self, sock) -> list[Packet]:
        out: list[Packet] = []
        while True:
            try:
                data, addr = sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # ICMP port unreachable from a peer that went away
                continue
            if addr not in self.peers:
                self.peers.append(addr)
            out.append((data, addr))
        return out


class UdpOut(_Base):
    """UDP to a fixed address."""

    def __init__(self, host: str, port: int):
        super().__init__()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.target = (host, port)
        self.sock.setblocking(False)
        try:
            self.sock.connect(self.target)
        except OSError as e:
            self.sock.close()
            raise TransportError(f"udpout:{host}:{port}: {e.strerror}") from None
        self._register(self.sock)

    def send(self, data: bytes) -> None:
        try:
            self.sock.send(data)
        except OSError:  # nobody listening yet: UDP loses it, as on a radio
            pass

    def _on_readable(self, sock) -> list[Packet]:
        out: list[Packet] = []
        while True:
            try:
                data = sock.recv(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break
            out.append((data, self.target))
        return out


class TcpClient(_Base):
    """A TCP connection to a vehicle. A refused connection is tried again for up to
    `connect_timeout_s`: a SITL started a moment ago may not be listening yet."""

    def __init__(self, host: str, port: int, connect_timeout_s: float = 5.0):
        super().__init__()
        end = time.monotonic() + connect_timeout_s
        while True:
            try:
                self.sock = socket.create_connection((host, port), timeout=max(0.1, end - time.monotonic()))
                break
            except ConnectionRefusedError as e:
                if time.monotonic() + _RECONNECT_S >= end:
                    raise TransportError(f"tcp:{host}:{port}: {e.strerror or e}") from None
                time.sleep(_RECONNECT_S)
            except OSError as e:
                raise TransportError(f"tcp:{host}:{port}: {e.strerror or e}") from None
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sock.setblocking(False)
        self.target = (host, port)
        self.connected = True
        self._register(self.sock)

    def send(self, data: bytes) -> None:
        if not self.connected:
            raise TransportError(f"tcp:{self.target[0]}:{self.target[1]}: connection closed")
        try:
            self.sock.setblocking(True)
            self.sock.sendall(data)
        except OSError as e:
            self.connected = False
            raise TransportError(f"tcp:{self.target[0]}:{self.target[1]}: {e.strerror or e}") from None
        finally:
            self.sock.setblocking(False)

    def _on_readable(self, sock) -> list[Packet]:
        data = _stream_read(sock)
        if data is None:
            return []
        if not data:
            self.connected = False
            self._unregister(sock)
            return []
        return [(data, self.target)]


class TcpServer(_Base):
    """Listening TCP socket; each accepted client is a peer (SITL's serial0 on 5760)."""

    def __init__(self, host: str, port: int):
        super().__init__()
        self.listener = _bound(socket.SOCK_STREAM, "tcpin", host, port)
        self.listener.listen(8)
        self.clients: dict[socket.socket, tuple[str, int]] = {}
        self._register(self.listener)

    @property
    def address(self) -> tuple[str, int]:
        return self.listener.getsockname()

    def send(self, data: bytes) -> None:
        for sock in list(self.clients):
            try:
                sock.setblocking(True)
                sock.settimeout(1.0)
                sock.sendall(data)
                sock.setblocking(False)
            except OSError:
                self._drop(sock)

    def _drop(self, sock) -> None:
        self.clients.pop(sock, None)
        self._unregister(sock)
        sock.close()

    def _on_readable(self, sock) -> list[Packet]:
        if sock is self.listener:
            try:
                client, addr = self.listener.accept()
            except OSError:
                return []
            client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            client.setblocking(False)
            self.clients[client] = addr
            self._register(client)
            return []
        data = _stream_read(sock)
        if data is None:
            return []
        if not data:
            self._drop(sock)
            return []
        return [(data, self.clients[sock])]

    def close(self) -> None:
        self.clients.clear()
        super().close()


class Serial(_Base):
    def __init__(self, device: str, baud: int):
        super().__init__()
        try:
            import serial  # pyserial, optional
        except ImportError:
            raise TransportError(f"{device}:{baud}: serial links need pyserial (pip install pyserial)") from None
        try:
            self.port = serial.Serial(device, baud, timeout=0)
        except (serial.SerialException, OSError) as e:
            raise TransportError(f"{device}:{baud}: {e}") from None
        self.device = device
        self._register(self.port)

    def send(self, data: bytes) -> None:
        self.port.write(data)

    def _on_readable(self, port) -> list[Packet]:
        data = port.read(port.in_waiting or 1)
        return [(data, self.device)] if data else []


class Fanout:
    """Several transports as one: send to all, receive from any."""

    def __init__(self, transports: Sequence):
        self.transports = list(transports)

    def send(self, data: bytes) -> None:
        for t in self.transports:
            t.send(data)

    def fileobjs(self) -> list:
        return [f for t in self.transports for f in t.fileobjs()]

    def receive(self, timeout_s: float) -> list[Packet]:
        sel = selectors.DefaultSelector()
        try:
            for t in self.transports:
                for f in t.fileobjs():
                    sel.register(f, selectors.EVENT_READ, t)
            out: list[Packet] = []
            for key, _ in sel.select(max(0.0, timeout_s)):
                out += key.data._on_readable(key.fileobj)
            return out
        finally:
            sel.close()

    def close(self) -> None:
        for t in self.transports:
            t.close()


def open_transport(connection: str | Endpoint):
    """Opens the transport a connection string names."""
    ep = parse_connection(connection) if isinstance(connection, str) else connection
    if ep.kind == "udpin":
        return UdpIn(ep.host, ep.port)
    if ep.kind == "udpout":
        return UdpOut(ep.host, ep.port)
    if ep.kind == "tcp":
        return TcpClient(ep.host, ep.port)
    if ep.kind == "tcpin":
        return TcpServer(ep.host, ep.port)
    return Serial(ep.device, ep.baud)

"""Listen-only packet capture on the non-loopback interfaces (AF_PACKET, needs CAP_NET_RAW):
counts UDP datagrams whose payload is RTPS (DDS), in either direction. Nothing is sent."""

from __future__ import annotations

import select
import socket
import struct
import threading

ETH_P_ALL = 0x0003


def external_interfaces() -> list[str]:
    return [name for _, name in socket.if_nameindex() if name != "lo"]


def _rtps(frame: bytes) -> bool:
    if len(frame) < 14:
        return False
    ethertype = struct.unpack("!H", frame[12:14])[0]
    off = 14
    if ethertype == 0x8100 and len(frame) >= 18:  # VLAN tag
        ethertype = struct.unpack("!H", frame[16:18])[0]
        off = 18
    if ethertype == 0x0800 and len(frame) >= off + 20:  # IPv4
        ihl = (frame[off] & 0x0F) * 4
        proto = frame[off + 9]
        udp = off + ihl
    elif ethertype == 0x86DD and len(frame) >= off + 40:  # IPv6 (no extension headers)
        proto = frame[off + 6]
        udp = off + 40
    else:
        return False
    return proto == 17 and frame[udp + 8 : udp + 12] == b"RTPS"


class RtpsCapture:
    """``with RtpsCapture() as cap: ...`` then ``cap.rtps`` (count) and ``cap.frames``."""

    def __init__(self, interfaces: list[str] | None = None) -> None:
        self.interfaces = interfaces if interfaces is not None else external_interfaces()
        self.rtps = 0
        self.frames = 0
        self._socks: list[socket.socket] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> RtpsCapture:
        for name in self.interfaces:
            s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(ETH_P_ALL))
            s.bind((name, 0))
            s.setblocking(False)
            self._socks.append(s)
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select(self._socks, [], [], 0.2)
            for s in ready:
                try:
                    frame = s.recv(65535)
                except OSError:
                    continue
                self.frames += 1
                self.rtps += _rtps(frame)

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        for s in self._socks:
            s.close()


def can_capture() -> bool:
    if not hasattr(socket, "AF_PACKET") or not external_interfaces():
        return False
    try:
        socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(ETH_P_ALL)).close()
        return True
    except OSError:  # PermissionError without CAP_NET_RAW
        return False


def on_loopback_only(run):
    """``run()`` under an RtpsCapture where this machine allows one; AssertionError if an
    RTPS datagram left loopback meanwhile. Returns what ``run`` returns."""
    import contextlib

    capture = RtpsCapture() if can_capture() else contextlib.nullcontext()
    with capture as cap:
        out = run()
    if cap is not None:
        assert cap.interfaces and cap.rtps == 0, (cap.interfaces, cap.rtps, cap.frames)
    return out

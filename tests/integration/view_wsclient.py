"""A small WebSocket client (RFC 6455) on the standard library, for the live-view tests.

Used to drive headless Chromium over the DevTools protocol and to talk to (and
misbehave towards) the view server. Frames from a client are masked, as the
RFC requires; `raw_frame` builds deliberately malformed ones.
"""
import base64
import json
import os
import socket
import struct
import urllib.parse


class Closed(Exception):
    def __init__(self, code, reason):
        super().__init__(f"closed {code} {reason!r}")
        self.code = code
        self.reason = reason


def handshake_request(host, path, origin=None, extra=()):
    key = base64.b64encode(os.urandom(16)).decode()
    lines = [f"GET {path} HTTP/1.1", f"Host: {host}", "Upgrade: websocket", "Connection: Upgrade",
             f"Sec-WebSocket-Key: {key}", "Sec-WebSocket-Version: 13"]
    if origin is not None:
        lines.append(f"Origin: {origin}")
    lines.extend(extra)
    return ("\r\n".join(lines) + "\r\n\r\n").encode()


def read_http_head(sock):
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = sock.recv(4096)
        if not chunk:
            break
        data += chunk
    head, _, rest = data.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    status = int(lines[0].split()[1]) if lines and len(lines[0].split()) > 1 else 0
    headers = {}
    for line in lines[1:]:
        k, _, v = line.partition(":")
        headers[k.strip().lower()] = v.strip()
    return status, headers, rest


def raw_frame(opcode, payload, fin=True, mask=True, rsv=0, length_override=None):
    b0 = (0x80 if fin else 0) | (rsv << 4) | opcode
    n = len(payload) if length_override is None else length_override
    mbit = 0x80 if mask else 0
    if n < 126:
        head = struct.pack("!BB", b0, mbit | n)
    elif n < 65536:
        head = struct.pack("!BBH", b0, mbit | 126, n)
    else:
        head = struct.pack("!BBQ", b0, mbit | 127, n)
    if not mask:
        return head + payload
    key = os.urandom(4)
    return head + key + bytes(b ^ key[i % 4] for i, b in enumerate(payload))


class WebSocket:
    def __init__(self, url, origin=None, timeout=10.0, extra=()):
        u = urllib.parse.urlparse(url)
        self.sock = socket.create_connection((u.hostname, u.port), timeout=timeout)
        host = f"{u.hostname}:{u.port}"
        self.sock.sendall(handshake_request(host, u.path or "/", origin, extra))
        self.status, self.headers, self.buf = read_http_head(self.sock)
        if self.status != 101:
            body = self.buf
            try:
                self.sock.settimeout(2)
                while True:
                    c = self.sock.recv(4096)
                    if not c:
                        break
                    body += c
            except OSError:
                pass
            self.body = body.decode("utf-8", "replace")
            self.sock.close()
            raise ConnectionRefusedError(f"HTTP {self.status}: {self.body.strip()}")

    def _read(self, n):
        while len(self.buf) < n:
            c = self.sock.recv(max(65536, n - len(self.buf)))
            if not c:
                raise Closed(1006, "connection lost")
            self.buf += c
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv_frame(self):
        b0, b1 = self._read(2)
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack("!H", self._read(2))[0]
        elif n == 127:
            n = struct.unpack("!Q", self._read(8))[0]
        key = self._read(4) if b1 & 0x80 else None
        data = self._read(n)
        if key:
            data = bytes(b ^ key[i % 4] for i, b in enumerate(data))
        return b0 & 0x80 != 0, b0 & 0x0F, data

    def recv(self):
        """The next message: (is_text, payload); raises Closed on a close frame."""
        parts, kind = [], None
        while True:
            fin, op, data = self.recv_frame()
            if op == 8:
                code = struct.unpack("!H", data[:2])[0] if len(data) >= 2 else 1005
                raise Closed(code, data[2:].decode("utf-8", "replace"))
            if op == 9:  # ping
                self.sock.sendall(raw_frame(10, data))
                continue
            if op == 10:
                continue
            if op in (1, 2):
                kind = op
            parts.append(data)
            if fin:
                return kind == 1, b"".join(parts)

    def send_text(self, text):
        self.sock.sendall(raw_frame(1, text.encode()))

    def send_raw(self, data):
        self.sock.sendall(data)

    def close(self):
        try:
            self.sock.sendall(raw_frame(8, struct.pack("!H", 1000)))
        except OSError:
            pass
        self.sock.close()


class Cdp:
    """The DevTools protocol over a WebSocket: call(method, **params) → result."""

    def __init__(self, ws_url):
        self.ws = WebSocket(ws_url, timeout=30.0)
        self.next_id = 0

    def call(self, method, **params):
        self.next_id += 1
        mid = self.next_id
        self.ws.send_text(json.dumps({"id": mid, "method": method, "params": params}))
        while True:
            _, data = self.ws.recv()
            msg = json.loads(data)
            if msg.get("id") == mid:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})

    def evaluate(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"evaluate failed: {r['exceptionDetails']}")
        return r["result"].get("value")

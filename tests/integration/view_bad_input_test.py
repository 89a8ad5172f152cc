#!/usr/bin/env python3
"""The live view against bad input, scripted: `horizon run --view` (simulated devices).

Refused addresses, wrong Host / Origin, malformed HTTP, malformed WebSocket
frames, too many viewers, and a seeded random fuzz of both; every one gets an
error answer, the server keeps serving and the daemon exits cleanly.
"""
import argparse
import json
import os
import random
import re
import signal
import socket
import struct
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from view_wsclient import Closed, WebSocket, handshake_request, raw_frame, read_http_head  # noqa: E402

FAILS = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILS.append(what)


def http(port, raw, timeout=5.0):
    """Sends raw bytes, returns (status, headers, body) of the answer (status 0: connection closed)."""
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    try:
        s.sendall(raw)
        try:
            s.shutdown(socket.SHUT_WR)
        except OSError:
            pass
        data = b""
        while True:
            try:
                c = s.recv(65536)
            except (ConnectionResetError, socket.timeout):
                break
            if not c:
                break
            data += c
    finally:
        s.close()
    if not data:
        return 0, {}, ""
    head, _, body = data.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    headers = {k.strip().lower(): v.strip() for k, _, v in (ln.partition(":") for ln in lines[1:])}
    return int(lines[0].split()[1]), headers, body.decode("utf-8", "replace")


def get(port, path, host=None, method="GET"):
    host = host or f"127.0.0.1:{port}"
    return http(port, f"{method} {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n".encode())


def alive(port):
    st, _, body = get(port, "/status.json")
    return st == 200 and "snapshots_published" in body


def refused(exe, args, needle):
    p = subprocess.run([exe, "run", "--no-rt", "-q", "--duration-s", "1"] + args, capture_output=True, text=True,
                       timeout=30)
    return p.returncode, p.stderr.strip(), p.returncode == 1 and needle in p.stderr


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--horizon", required=True)
    ap.add_argument("--fuzz", type=int, default=400, help="random inputs of each kind")
    a = ap.parse_args()

    # --- addresses and flags refused before anything runs
    for args, needle in ((["--view", "0.0.0.0:0"], "not a loopback address"),
                         (["--view", "192.0.2.1:8080"], "--view-allow-remote"),
                         (["--view", "[::]:0"], "not a loopback address"),
                         (["--view", "abc"], "expected [ADDR:]PORT"),
                         (["--view", "127.0.0.1:70000"], "not a port number"),
                         (["--view", "::1:80"], "[ADDR]:PORT"),
                         (["--view", "0", "--view-clients", "0"], "--view-clients"),
                         (["--view-allow-remote"], "--view-allow-remote needs --view")):
        rc, err, ok = refused(a.horizon, args, needle)
        check(ok, f"{' '.join(args)} refused (exit {rc}): {err.splitlines()[-1] if err else ''}")

    p = subprocess.Popen([a.horizon, "run", "--no-rt", "-q", "--duration-s", "60", "--view", "0", "--view-clients", "2"],
                         stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    port = None
    deadline = time.time() + 20
    err_lines = []
    while time.time() < deadline and port is None:
        line = p.stderr.readline()
        err_lines.append(line)
        m = re.search(r"view: http://127\.0\.0\.1:(\d+)/", line)
        if m:
            port = int(m.group(1))
    if port is None:
        p.kill()
        print("FAIL: no view URL from horizon run:\n" + "".join(err_lines))
        return 1
    origin = f"http://127.0.0.1:{port}"
    ws_url = f"ws://127.0.0.1:{port}/ws"
    try:
        # --- HTTP: the page, read-only, Host checked
        st, h, body = get(port, "/")
        check(st == 200 and "text/html" in h.get("content-type", "") and "<canvas" in body, "GET / serves the page")
        check("default-src 'none'" in h.get("content-security-policy", ""), "the page has a restrictive CSP")
        check(get(port, "/view.js")[0] == 200 and get(port, "/view.css")[0] == 200, "scripts and style embedded")
        check(get(port, "/../../etc/passwd")[0] in (400, 404), "no file from disk")
        check(get(port, "/nope")[0] == 404, "unknown path → 404")
        for m in ("POST", "PUT", "DELETE", "PATCH", "OPTIONS"):
            st, h, body = get(port, "/", method=m)
            check(st == 405 and h.get("allow") == "GET, HEAD", f"{m} → 405 (read-only)")
        st, _, body = get(port, "/", host="evil.example:80")
        check(st == 403 and "Host" in body, f"foreign Host → 403 ({body.strip()})")
        check(get(port, "/", host=f"localhost:{port}")[0] == 200, "Host localhost:PORT accepted")

        # --- malformed HTTP
        for raw, want, name in ((b"\x00\xff\xfe garbage\r\n\r\n", 400, "binary garbage"),
                                (b"GET / HTTP/1.1\r\nHost: x\r\n" + b"X-Long: " + b"a" * 9000 + b"\r\n\r\n", 431,
                                 "9 kB header"),
                                (f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Length: 10\r\n\r\n0123456789"
                                 .encode(), 413, "a body"),
                                (b"GET / HTTP/1.1\r\nHost 127.0.0.1\r\n\r\n", 400, "header without colon"),
                                (b"GET\r\n\r\n", 400, "no target"),
                                (f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\n"
                                 .encode(), 400, "bad chunk")):
            st = http(port, raw)[0]
            check(st == want, f"malformed HTTP ({name}) → {st} (want {want})")

        # --- WebSocket: Origin checked
        for org, name in ((None, "no Origin"), ("http://evil.example", "foreign Origin"),
                          (f"http://127.0.0.1:{port + 1}", "other port"), ("null", "null Origin")):
            try:
                WebSocket(ws_url, origin=org).close()
                check(False, f"WebSocket with {name} refused")
            except ConnectionRefusedError as e:
                check("403" in str(e) and "Origin" in str(e), f"WebSocket with {name} refused: {e}")
        # Good viewer: hello, then binary frames.
        v1 = WebSocket(ws_url, origin=origin)
        is_text, hello = v1.recv()
        hello = json.loads(hello)
        check(is_text and hello.get("type") == "hello" and hello.get("source") == "daemon", "hello message")
        is_text, frame = v1.recv()
        check(not is_text and frame[:4] == b"HZV1", f"binary frame ({len(frame)} bytes)")
        # Too many viewers (limit 2): the third is told why and closed.
        v2 = WebSocket(ws_url, origin=origin)
        v3 = WebSocket(ws_url, origin=origin)
        try:
            while True:
                v3.recv()
        except Closed as e:
            check(e.code == 1013 and "too many viewers" in e.reason, f"third viewer refused: {e.code} {e.reason}")
        v2.close()
        v1.close()

        # --- malformed WebSocket frames: each session is closed with an error, the server lives on
        bad_frames = {
            "unmasked frame": raw_frame(1, b"hello", mask=False),
            "reserved bits": raw_frame(1, b"hello", rsv=4),
            "unknown opcode 3": raw_frame(3, b"x"),
            "fragmented ping": raw_frame(9, b"x", fin=False),
            "ping of 200 bytes": raw_frame(9, b"x" * 200),
            "message over 1 kB": raw_frame(2, b"y" * 5000),
            "continuation without start": raw_frame(0, b"x"),
            "invalid UTF-8 text": raw_frame(1, b"\xff\xfe\xfd"),
            "close with bad code": raw_frame(8, struct.pack("!H", 999)),
            "length 2^63": raw_frame(2, b"", length_override=(1 << 63) - 1) + b"abc",
        }
        time.sleep(0.3)
        for name, data in bad_frames.items():
            ws = WebSocket(ws_url, origin=origin)
            ws.send_raw(data)
            code = None
            try:
                for _ in range(200):
                    ws.recv()
            except Closed as e:
                code = e.code
            except OSError:
                code = "reset"
            ws.sock.close()
            check(code in (1002, 1007, 1009, 1006, "reset"), f"WebSocket {name} → closed ({code})")
        check(alive(port), "server alive after malformed frames")

        # --- seeded fuzz: random bytes and mutated requests on HTTP; random frames after a handshake
        rng = random.Random(19)
        good = f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode()
        hs = handshake_request(f"127.0.0.1:{port}", "/ws", origin)
        answered = 0
        for i in range(a.fuzz):
            kind = i % 3
            if kind == 0:
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
            else:
                src = bytearray(good if kind == 1 else hs)
                for _ in range(rng.randrange(1, 6)):
                    pos = rng.randrange(len(src))
                    op = rng.randrange(3)
                    if op == 0:
                        src[pos] = rng.randrange(256)
                    elif op == 1:
                        del src[pos]
                    else:
                        src[pos:pos] = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 20)))
                data = bytes(src)
            try:
                st = http(port, data, timeout=3)[0]
            except OSError:
                st = -1
            answered += st != 0
        check(alive(port), f"server alive after {a.fuzz} fuzzed requests ({answered} answered)")
        for i in range(a.fuzz // 4):
            try:
                ws = WebSocket(ws_url, origin=origin)
                ws.send_raw(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200))))
                ws.sock.settimeout(1.0)
                try:
                    for _ in range(5):
                        ws.recv()
                except (Closed, OSError):
                    pass
                ws.sock.close()
            except (ConnectionRefusedError, OSError) as e:
                check(False, f"fuzz handshake {i} refused: {e}")
                break
        time.sleep(0.5)
        st, _, body = get(port, "/status.json")
        check(st == 200, "server alive after fuzzed WebSocket frames")
        stats = json.loads(body) if st == 200 else {}
        print("server counters:", json.dumps(stats))
        check(stats.get("http_errors", 0) > 0 and stats.get("ws_errors", 0) > 0 and stats.get("clients_refused", 0) > 0,
              "errors and refusals counted")
    finally:
        p.send_signal(signal.SIGINT)
        try:
            out, err = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate()
    check(p.returncode == 0, f"horizon run exited {p.returncode} after SIGINT")
    check("terminate" not in err and "Sanitizer" not in err, "no crash report")
    m = re.search(r"view: .*", err)
    print(m.group(0) if m else "no view summary")
    check(m is not None, "view summary printed")
    print(f"{len(FAILS)} failed")
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())

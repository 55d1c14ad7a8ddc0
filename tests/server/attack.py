#!/usr/bin/env python3
"""Bounded attacks on `rescuemap serve` for scripts/test_server_load.sh (issue 15),
stdlib only, loopback (127.0.0.1) only, each ending by itself after SECONDS.

   attack.py slowloris PORT SECONDS [N=200] [PERIOD=3]
       N sockets, each sends a request line and then one header line every PERIOD s
       and never ends its head; a socket the server closes is reopened.
   attack.py sse-churn PORT SECONDS [N=300]
       N clients open /api/events?since=0, read for 0.05-0.5 s, close, reconnect.
   attack.py header-bomb PORT SECONDS [N=8] [HEADERS=1000000]
       N requests (4 at a time) of HEADERS short header lines (~15 MB each).
   attack.py probe PORT SECONDS [PERIOD=0.05]
       GET /api/status on a fresh connection every PERIOD s; prints the latency
       percentiles and fails (exit 1) on any error or non-200 answer.

Every attack prints one line "attack=... key=value ..." with what it did."""
import random, selectors, socket, sys, threading, time

HOST = "127.0.0.1"  # never any other address (workplace rule: loopback only)


def connect(port, timeout=5.0):
    s = socket.create_connection((HOST, port), timeout=timeout)
    s.setblocking(False)
    return s


def slowloris(port, seconds, n=200, period=3.0):
    sel = selectors.DefaultSelector()
    end = time.time() + seconds
    opened = cut = lines = 0
    socks = {}

    def open_one():
        nonlocal opened
        try:
            s = connect(port)
        except OSError:
            return
        try:
            s.send(b"GET /api/status HTTP/1.1\r\nHost: x\r\n")
        except OSError:
            s.close()
            return
        opened += 1
        # Spread the sockets over the period so the server sees a steady trickle.
        socks[s] = time.time() + random.uniform(0, period)
        sel.register(s, selectors.EVENT_READ)

    for _ in range(n):
        open_one()
    while time.time() < end:
        for key, _ in sel.select(timeout=0.05):
            s = key.fileobj
            try:
                data = s.recv(4096)
            except OSError:
                data = b""
            if not data:  # closed by the server: its deadline cut us
                cut += 1
                sel.unregister(s)
                del socks[s]
                s.close()
                open_one()
        now = time.time()
        for s, due in list(socks.items()):
            if now >= due:
                try:
                    s.send(b"X-Slow-%d: %d\r\n" % (lines, lines))
                    lines += 1
                except OSError:
                    pass
                socks[s] = now + period
    for s in socks:
        s.close()
    print("attack=slowloris sockets=%d opened=%d cut_by_server=%d header_lines=%d" % (n, opened, cut, lines))


def sse_churn(port, seconds, n=300):
    sel = selectors.DefaultSelector()
    end = time.time() + seconds
    streams = events = bytes_in = failed = 0
    socks = {}

    def open_one():
        nonlocal streams, failed
        try:
            s = connect(port)
            s.send(b"GET /api/events?since=0 HTTP/1.1\r\nHost: x\r\n\r\n")
        except OSError:
            failed += 1
            return
        streams += 1
        socks[s] = time.time() + random.uniform(0.05, 0.5)
        sel.register(s, selectors.EVENT_READ)

    def drop(s):
        sel.unregister(s)
        del socks[s]
        s.close()

    for _ in range(n):
        open_one()
    while time.time() < end:
        for key, _ in sel.select(timeout=0.02):
            s = key.fileobj
            try:
                data = s.recv(65536)
            except OSError:
                data = b""
            if not data:
                drop(s)
                open_one()
                continue
            bytes_in += len(data)
            events += data.count(b"\nevent: ")
        now = time.time()
        for s, due in list(socks.items()):
            if now >= due:
                drop(s)
                open_one()
    for s in list(socks):
        s.close()
    print("attack=sse-churn clients=%d streams_opened=%d events=%d bytes=%d connect_failures=%d"
          % (n, streams, events, bytes_in, failed))
    return 0


def header_bomb(port, seconds, n=8, headers=1000000):
    end = time.time() + seconds
    answers = {}
    lock = threading.Lock()
    block = b"".join(b"X-Bomb-%07d: y\r\n" % i for i in range(10000))  # ~200 kB, sent over and over

    def one(k):
        code = "none"
        try:
            s = socket.create_connection((HOST, port), timeout=5)
            got = []

            def reader():
                try:
                    got.append(s.recv(4096))
                except OSError:
                    pass

            t = threading.Thread(target=reader)
            t.start()
            s.sendall(b"GET /api/status HTTP/1.1\r\nHost: x\r\n")
            sent = 0
            try:
                while sent < headers and time.time() < end:
                    s.sendall(block)
                    sent += 10000
                s.sendall(b"\r\n")  # a complete head: the server must not have parsed it all
            except OSError:
                pass  # the server closed after answering: expected
            t.join(timeout=5)
            if got and got[0].startswith(b"HTTP/1.1 "):
                code = got[0][9:12].decode()
            s.close()
        except OSError as e:
            code = "error:%s" % e.__class__.__name__
        with lock:
            answers[code] = answers.get(code, 0) + 1

    done = 0
    while done < n and time.time() < end:
        batch = [threading.Thread(target=one, args=(done + i,)) for i in range(min(4, n - done))]
        for t in batch:
            t.start()
        for t in batch:
            t.join()
        done += len(batch)
    print("attack=header-bomb requests=%d headers_each=%d answers=%s"
          % (done, headers, ",".join("%s:%d" % kv for kv in sorted(answers.items()))))
    return 0 if set(answers) == {"431"} else 1


def probe(port, seconds, period=0.05):
    end = time.time() + seconds
    lat, errors = [], []
    while time.time() < end:
        t0 = time.time()
        try:
            s = socket.create_connection((HOST, port), timeout=5)
            s.settimeout(5)
            s.sendall(b"GET /api/status HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            data = b""
            while True:
                chunk = s.recv(65536)
                if not chunk:
                    break
                data += chunk
            s.close()
            if not data.startswith(b"HTTP/1.1 200"):
                errors.append(data[:40])
        except OSError as e:
            errors.append(repr(e))
        lat.append((time.time() - t0) * 1000.0)
        time.sleep(max(0.0, period - (time.time() - t0)))
    lat.sort()
    pct = lambda q: lat[min(len(lat) - 1, int(q * len(lat)))] if lat else float("nan")
    print("probe requests=%d errors=%d p50_ms=%.1f p99_ms=%.1f max_ms=%.1f"
          % (len(lat), len(errors), pct(0.5), pct(0.99), lat[-1] if lat else float("nan")))
    if errors:
        print("probe first errors:", errors[:3], file=sys.stderr)
    return 1 if errors else 0


def wait_port(port, limit=30.0):
    """The server may still be starting: the attack begins as soon as it listens."""
    end = time.time() + limit
    while time.time() < end:
        try:
            socket.create_connection((HOST, port), timeout=1).close()
            return
        except OSError:
            time.sleep(0.01)
    sys.exit("attack: nothing listens on port %d" % port)


if __name__ == "__main__":
    mode, port, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    extra = [float(a) for a in sys.argv[4:]]
    wait_port(port)
    if mode == "slowloris":
        slowloris(port, seconds, int(extra[0]) if extra else 200, extra[1] if len(extra) > 1 else 3.0)
        sys.exit(0)
    if mode == "sse-churn":
        sys.exit(sse_churn(port, seconds, int(extra[0]) if extra else 300))
    if mode == "header-bomb":
        sys.exit(header_bomb(port, seconds, int(extra[0]) if extra else 8, int(extra[1]) if len(extra) > 1 else 1000000))
    if mode == "probe":
        sys.exit(probe(port, seconds, extra[0] if extra else 0.05))
    sys.exit("unknown mode " + mode)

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

Options (anywhere after the mode): --ready=FILE writes FILE once the attack is
established (slowloris: all N sockets open; sse-churn: all N streams open;
header-bomb: the first 4 bombs answered), so a timed measurement can start after it;
--nice=N lowers the attack's priority by N from then on (the attacker stands for
other machines; its start is not niced so that it is established at once on a busy
machine). SIGTERM ends an attack early, still printing its line.

Every attack prints one line "attack=... key=value ... seconds=S" with what it did."""
import os, random, selectors, signal, socket, sys, threading, time

HOST = "127.0.0.1"  # never any other address (workplace rule: loopback only)
READY_FILE = None
NICE = 0
STOP = threading.Event()  # set by SIGTERM


def running(end):
    return not STOP.is_set() and time.time() < end


def ready():
    """The attack is established: lower its priority (threads started from here on
    inherit it; on Linux the nice value is per thread), then tell the load script.
    Called once, from the main thread."""
    global READY_FILE, NICE
    if NICE:
        os.nice(NICE)
        NICE = 0
    if READY_FILE:
        with open(READY_FILE + ".tmp", "w") as f:
            f.write("%.3f\n" % time.time())
        os.rename(READY_FILE + ".tmp", READY_FILE)
        READY_FILE = None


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

    t0 = time.time()
    for _ in range(n):
        open_one()
    ready()
    while running(end):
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
    print("attack=slowloris sockets=%d opened=%d cut_by_server=%d header_lines=%d seconds=%.1f"
          % (n, opened, cut, lines, time.time() - t0))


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

    t0 = time.time()
    for _ in range(n):
        open_one()
    ready()
    while running(end):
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
    print("attack=sse-churn clients=%d streams_opened=%d events=%d bytes=%d connect_failures=%d seconds=%.1f"
          % (n, streams, events, bytes_in, failed, time.time() - t0))
    return 0


def header_bomb(port, seconds, n=8, headers=1000000):
    end = time.time() + seconds
    answers = {}
    lock = threading.Lock()
    block = b"".join(b"X-Bomb-%07d: y\r\n" % i for i in range(10000))  # ~200 kB, sent over and over
    heard = [0]  # answers read so far

    def one(k):
        if not running(end):
            return  # no time left to send a head over the limit: not an attack request
        code = "none"
        try:
            s = socket.create_connection((HOST, port), timeout=5)
            got = []

            def reader():
                try:
                    got.append(s.recv(4096))
                    with lock:
                        heard[0] += 1
                except OSError:
                    pass

            t = threading.Thread(target=reader)
            t.start()
            s.sendall(b"GET /api/status HTTP/1.1\r\nHost: x\r\n")
            sent = 0
            try:
                # The first block (~200 kB) always goes: a started request is a bomb over
                # any header limit, even when the time ends or SIGTERM comes meanwhile.
                while sent == 0 or (sent < headers and running(end)):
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

    t0 = time.time()
    done = 0
    while done < n and running(end):
        batch = [threading.Thread(target=one, args=(done + i,)) for i in range(min(4, n - done))]
        for t in batch:
            t.start()
        if done == 0:
            # Established once the first bombs are answered: the server may hold each
            # refused connection unread for its linger time (http_server.cpp, hold_close)
            # before the senders see it closed.
            while heard[0] < len(batch) and any(t.is_alive() for t in batch):
                time.sleep(0.01)
            ready()
        for t in batch:
            t.join()
        done += len(batch)
    done = sum(answers.values())  # requests started after a SIGTERM are not sent
    print("attack=header-bomb requests=%d headers_each=%d answers=%s seconds=%.1f"
          % (done, headers, ",".join("%s:%d" % kv for kv in sorted(answers.items())), time.time() - t0))
    return 0 if set(answers) == {"431"} else 1


def probe(port, seconds, period=0.05):
    end = time.time() + seconds
    lat, errors = [], []
    while running(end):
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
    while running(end):
        try:
            socket.create_connection((HOST, port), timeout=1).close()
            return
        except OSError:
            time.sleep(0.01)
    sys.exit("attack: nothing listens on port %d" % port)


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, lambda *_: STOP.set())
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    for a in sys.argv[1:]:
        if a.startswith("--ready="):
            READY_FILE = a[len("--ready="):]
        elif a.startswith("--nice="):
            NICE = int(a[len("--nice="):])
        elif a.startswith("--"):
            sys.exit("attack: unknown option " + a)
    mode, port, seconds = args[0], int(args[1]), float(args[2])
    extra = [float(a) for a in args[3:]]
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

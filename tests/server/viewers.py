#!/usr/bin/env python3
"""N emulated viewers of `rescuemap serve` (stdlib only): each reads the SSE stream
from since=0 and fetches every new scan's point buffer, as web/ does.
   viewers.py PORT N SECONDS        -> prints "events=E points_bytes=B errors=X"
Or stalled clients that send requests and never read:
   viewers.py PORT N SECONDS --stall"""
import http.client, socket, sys, threading, time

port, n, seconds = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
stall = "--stall" in sys.argv
lock = threading.Lock()
totals = {"events": 0, "bytes": 0, "errors": 0}
end = time.time() + seconds

def connect():
    # The server may still be starting: retry for a few seconds.
    for _ in range(100):
        try:
            return socket.create_connection(("127.0.0.1", port), timeout=5)
        except OSError:
            time.sleep(0.05)
    raise OSError("cannot connect to port %d" % port)

def viewer():
    try:
        s = connect()
        s.sendall(b"GET /api/events?since=0 HTTP/1.1\r\nHost: x\r\n\r\n")
        f = s.makefile("rb")
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        while time.time() < end:
            try:
                line = f.readline()
            except socket.timeout:
                continue
            if not line:
                break
            if line.startswith(b"data: {\"index\""):
                idx = line.split(b"\"index\":")[1].split(b",")[0]
                conn.request("GET", "/api/scans/%s/points" % idx.decode())
                r = conn.getresponse()
                body = r.read()
                with lock:
                    totals["events"] += 1
                    totals["bytes"] += len(body)
                    if r.status != 200:
                        totals["errors"] += 1
        s.close()
    except Exception as e:  # noqa: BLE001 - counted, printed
        with lock:
            totals["errors"] += 1
        print("viewer error:", e, file=sys.stderr)

def staller(k):
    socks = []
    try:
        for path in (b"/api/events?since=0", b"/api/scans/0/points", b"/api/status"):
            s = connect()
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            # Pipelined requests, never read: the server must give up on us.
            s.sendall((b"GET " + path + b" HTTP/1.1\r\nHost: x\r\n\r\n") * 50)
            socks.append(s)
    except Exception as e:  # noqa: BLE001
        print("staller error:", e, file=sys.stderr)
    while time.time() < end:
        time.sleep(0.2)
    for s in socks:
        s.close()

threads = [threading.Thread(target=staller if stall else viewer, args=((i,) if stall else ())) for i in range(n)]
for t in threads:
    t.start()
for t in threads:
    t.join()
print("events=%d points_bytes=%d errors=%d" % (totals["events"], totals["bytes"], totals["errors"]))

#!/usr/bin/env python3
"""Attacks on a running kinesphere-serve, loopback only (issue 19, 10-13;
issue 24, 8), each with the figure that says whether the server withstood it.

    bench/serve_attacks.py --port 8080 [--pid PID] [ATTACK ...]

ATTACK (default: all): idle, slowloris, header, ranges, connections,
pipeline. The attackers connect from 127.0.0.2 (all of 127.0.0.0/8 is
loopback on Linux), the victim, a client asking for `--victim` (default
/api/performances), from 127.0.0.1, so that a limit per client address
tells them apart as it would two machines.

  idle        --sockets (64) sockets connect and send nothing; the victim
              asks 5 times meanwhile: its latency (s).
  slowloris   the same sockets send a request line and then one header
              byte per second.
  header      one socket sends an endless header line (no newline) as fast
              as the server takes it, up to --header-mb (64) MB: how much
              the server read before it answered or closed, its peak RSS
              (with --pid), whether it still answers.
  ranges      one request with `Range: bytes=0-,0-,...` (--ranges, 2000
              parts) for the victim target: the answer's size and the
              server's peak RSS.
  connections --connections (2000) sockets opened and held, from
              --sources (1) addresses (the server's file descriptors; run
              it under `ulimit -n 256` and give many sources to exhaust
              them): whether the victim is answered meanwhile and after.
  pipeline    three requests in one write on one connection: how many
              answers come back.

With --pid the script reads VmHWM (peak RSS) from /proc/PID/status and says
whether the process is still alive after each attack. Standard library
only; every socket is closed before the script ends; nothing is written.
"""
import argparse
import os
import socket
import sys
import threading
import time

ATTACKER = "127.0.0.2"
VICTIM = "127.0.0.1"


def connect(port, source, timeout=5.0):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.settimeout(timeout)
    s.bind((source, 0))
    s.connect(("127.0.0.1", port))
    return s


class Answers:
    """Reads HTTP answers one after another from one socket (headers and a
    Content-Length body each), keeping what came after the last."""

    def __init__(self, sock):
        self.s = sock
        self.buf = b""

    def _fill(self):
        chunk = self.s.recv(65536)
        if not chunk:
            raise EOFError
        self.buf += chunk

    def next(self, deadline_s):
        self.s.settimeout(deadline_s)
        try:
            while b"\r\n\r\n" not in self.buf:
                self._fill()
            head, _, rest = self.buf.partition(b"\r\n\r\n")
            length = 0
            for line in head.split(b"\r\n")[1:]:
                k, _, v = line.partition(b":")
                if k.strip().lower() == b"content-length":
                    length = int(v.strip())
            while len(rest) < length:
                self._fill()
                head, _, rest = self.buf.partition(b"\r\n\r\n")
        except EOFError:
            a, self.buf = self.buf, b""
            return a
        self.buf = rest[length:]
        return head + b"\r\n\r\n" + rest[:length]


def read_answer(s, deadline_s):
    return Answers(s).next(deadline_s)


def victim_request(port, target, timeout=30.0):
    """(seconds, status line or error) of one request from 127.0.0.1."""
    t0 = time.monotonic()
    try:
        s = connect(port, VICTIM, timeout)
        s.sendall(("GET %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n"
                   "Connection: close\r\n\r\n" % (target, port)).encode())
        a = read_answer(s, timeout)
        s.close()
        line = a.split(b"\r\n", 1)[0].decode("latin-1") or "no answer"
    except OSError as e:
        line = "error: %s" % e
    return time.monotonic() - t0, line


def peak_rss_mb(pid):
    if pid is None:
        return None
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def alive(pid):
    if pid is None:
        return None
    try:
        os.kill(pid, 0)
        with open("/proc/%d/status" % pid) as f:
            return "State:\tZ" not in f.read()
    except OSError:
        return False


def report(args, name, **figures):
    if args.pid is not None:
        figures["server_alive"] = alive(args.pid)
        figures["server_peak_rss_mb"] = peak_rss_mb(args.pid)
    print(name + ": " + ", ".join(
        "%s=%s" % (k, ("%.3f" % v) if isinstance(v, float) else v)
        for k, v in figures.items()))
    sys.stdout.flush()


def victims(args, count=5):
    times, lines = [], []
    for _ in range(count):
        t, line = victim_request(args.port, args.victim)
        times.append(t)
        lines.append(line)
    return max(times), sorted(set(lines))


def attack_idle(args, slow=False):
    socks = []
    for _ in range(args.sockets):
        try:
            socks.append(connect(args.port, ATTACKER))
        except OSError:
            break
    stop = threading.Event()

    def trickle():
        # A request line, then one header byte a second, never ending it.
        for s in socks:
            try:
                s.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
            except OSError:
                pass
        while not stop.wait(1.0):
            for s in socks:
                try:
                    s.sendall(b"a")
                except OSError:
                    pass

    t = None
    if slow:
        t = threading.Thread(target=trickle, daemon=True)
        t.start()
        time.sleep(0.5)
    worst, lines = victims(args)
    # Still held open by the server after its deadlines?
    time.sleep(args.hold)
    open_after = 0
    for s in socks:
        try:
            s.setblocking(False)
            if s.recv(1, socket.MSG_PEEK) == b"":
                continue  # closed by the server
            open_after += 1  # it answered something
        except BlockingIOError:
            open_after += 1
        except OSError:
            pass
    stop.set()
    for s in socks:
        s.close()
    if t:
        t.join(2)
    report(args, "slowloris" if slow else "idle", sockets=len(socks),
           victim_worst_s=worst, victim_answers=lines,
           attackers_open_after_s=args.hold, attackers_still_open=open_after)


def attack_header(args):
    s = connect(args.port, ATTACKER, 10)
    s.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Endless: ")
    sent = 0
    chunk = b"a" * 65536
    limit = args.header_mb * 1024 * 1024
    t0 = time.monotonic()
    answer = b""
    s.settimeout(10)
    try:
        while sent < limit:
            n = s.send(chunk)
            sent += n
    except OSError as e:
        pass
    try:
        answer = s.recv(200)
    except OSError:
        pass
    s.close()
    line = answer.split(b"\r\n", 1)[0].decode("latin-1") or "closed"
    worst, lines = victims(args, 2)
    report(args, "header", bytes_sent=sent, seconds=time.monotonic() - t0,
           answer=line, victim_after=lines)


def attack_ranges(args):
    s = connect(args.port, ATTACKER, 60)
    ranges = ",".join(["0-"] * args.ranges)
    s.sendall(("GET %s HTTP/1.1\r\nHost: 127.0.0.1\r\nRange: bytes=%s\r\n"
               "Connection: close\r\n\r\n" % (args.victim, ranges)).encode())
    got = 0
    first = b""
    t0 = time.monotonic()
    try:
        while True:
            c = s.recv(1 << 20)
            if not c:
                break
            if not first:
                first = c[:200]
            got += len(c)
    except OSError:
        pass
    s.close()
    line = first.split(b"\r\n", 1)[0].decode("latin-1") or "closed"
    worst, lines = victims(args, 2)
    report(args, "ranges", parts=args.ranges, answer=line, answer_bytes=got,
           seconds=time.monotonic() - t0, victim_after=lines)


def attack_connections(args):
    socks, refused = [], 0
    t0 = time.monotonic()
    for _ in range(args.connections):
        if time.monotonic() - t0 > 15:
            break  # the backlog is full: connects wait
        # From --sources addresses in turn, to pass a per-client limit.
        source = "127.0.%d.%d" % (2 + len(socks) % args.sources // 250,
                                  2 + len(socks) % args.sources % 250)
        try:
            socks.append(connect(args.port, source, 0.5))
        except OSError:
            refused += 1
    during_t, during = victim_request(args.port, args.victim, 10)
    for s in socks:
        s.close()
    time.sleep(1.0)
    after_t, after = victim_request(args.port, args.victim, 10)
    report(args, "connections", opened=len(socks), failed=refused,
           victim_during=during, victim_during_s=during_t,
           victim_after=after, victim_after_s=after_t)


def attack_pipeline(args):
    s = connect(args.port, ATTACKER, 10)
    one = "GET %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n\r\n" % (args.victim,
                                                              args.port)
    s.sendall((one * 3).encode())
    answers = 0
    reader = Answers(s)
    try:
        for _ in range(3):
            a = reader.next(5)
            if not a.startswith(b"HTTP/1."):
                break
            answers += 1
    except OSError:
        pass
    s.close()
    report(args, "pipeline", requests=3, answers=answers)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--pid", type=int)
    p.add_argument("--victim", default="/api/performances")
    p.add_argument("--sockets", type=int, default=64)
    p.add_argument("--hold", type=float, default=12.0,
                   help="seconds after which the attackers' sockets are "
                   "checked for being closed by the server")
    p.add_argument("--header-mb", type=int, default=64)
    p.add_argument("--ranges", type=int, default=2000)
    p.add_argument("--connections", type=int, default=2000)
    p.add_argument("--sources", type=int, default=1,
                   help="client addresses the connections come from "
                   "(127.0.x.y), to exhaust descriptors past a per-client "
                   "limit")
    p.add_argument("attacks", nargs="*",
                   default=["idle", "slowloris", "header", "ranges",
                            "connections", "pipeline"])
    args = p.parse_args()
    table = {
        "idle": lambda: attack_idle(args),
        "slowloris": lambda: attack_idle(args, slow=True),
        "header": lambda: attack_header(args),
        "ranges": lambda: attack_ranges(args),
        "connections": lambda: attack_connections(args),
        "pipeline": lambda: attack_pipeline(args),
    }
    for a in args.attacks:
        if a not in table:
            p.error("unknown attack %r" % a)
        table[a]()


if __name__ == "__main__":
    main()

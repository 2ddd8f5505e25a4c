#!/usr/bin/env python3
"""The survey's answers through `kill -9` of the server, measured from outside (docs/SURVEY.md,
"Durability").

    tests/survey/probe_durability.py BINARY [KILLS [CLIENTS]]

Starts `BINARY survey serve` on a hand-made test (4 methods, 2 clips: 12 pairs a participant,
stand-in videos) and lets CLIENTS threads (default 8) run participants through it without pause:
POST /start, then every pair's answer. Meanwhile the server is killed with SIGKILL KILLS times
(default 25), each after a random 0.3 to 1.5 s of serving, and restarted on the same database and
port. A client whose request got no reply sends the same answer again once the server is back.
At the end the database must hold every acknowledged answer (a 303) exactly once with its choice,
no answer that was neither acknowledged nor found already recorded on a retry (a 409), and pass
SQLite's integrity check. Prints the figures and exits non-zero when anything was lost, doubled,
changed or corrupted."""
import http.client
import json
import os
import random
import re
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time

METHODS = ["real", "dpds", "slds", "brand"]
CLIPS = ["c1", "c2"]
CHOICES = ["left", "right", "undecided"]


def make_test(work):
    os.makedirs(os.path.join(work, "pool"), exist_ok=True)
    videos = []
    for c, clip in enumerate(CLIPS):
        for m, method in enumerate(METHODS):
            name = f"{clip}.{method}.mp4"
            with open(os.path.join(work, "pool", name), "wb") as out:
                out.write(b"v" * 1000)
            videos.append({"id": f"{c:08x}{m:08x}", "clip": clip, "method": method, "file": f"pool/{name}",
                           "bytes": 1000, "seconds": 3})
    test = {"format": "lipmotion-survey", "version": 1, "test_id": "00112233aabbccdd", "seed": 1,
            "methods": METHODS, "clips": CLIPS, "videos": videos}
    path = os.path.join(work, "survey.json")
    with open(path, "w") as out:
        json.dump(test, out)
    return path


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, binary, test, db, port):
        self.command = [binary, "survey", "serve", test, "--db", db, "--port", str(port)]
        self.process = None

    def start(self):
        for _ in range(100):  # the port may still be held for a moment by the killed process
            self.process = subprocess.Popen(self.command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
            if self.process.stdout.readline():
                return
            self.process.wait()
            time.sleep(0.1)
        raise RuntimeError("the server does not start again")

    def kill(self):
        self.process.send_signal(signal.SIGKILL)
        self.process.wait()

    def stop(self):
        self.process.send_signal(signal.SIGTERM)
        self.process.wait()


class Ledger:
    """What the clients were told, under one lock."""

    def __init__(self):
        self.lock = threading.Lock()
        self.acknowledged = {}  # (token, pair) -> choice: answered 303
        self.found_recorded = {}  # (token, pair) -> choice: a retry answered 409 "already answered"
        self.doubly_acknowledged = 0
        self.unexpected = []
        self.retries = 0


def request(port, method, path, body=b""):
    """(status, Location) or None when the server gave no reply (killed, or not yet back)."""
    try:
        connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        connection.request(method, path, body, {"Content-Type": "application/x-www-form-urlencoded"})
        reply = connection.getresponse()
        reply.read()
        connection.close()
        return reply.status, reply.getheader("Location", "")
    except (OSError, http.client.HTTPException):
        return None


def participant(port, ledger, rng, stop):
    while not stop.is_set():
        started = request(port, "POST", "/start")
        if started is None:
            time.sleep(0.05)
            continue
        match = re.fullmatch(r"/p/([0-9a-f]{32})/1", started[1] or "")
        if started[0] != 303 or not match:
            with ledger.lock:
                ledger.unexpected.append(f"POST /start: {started}")
            return
        token = match.group(1)
        for pair in range(1, len(METHODS) * (len(METHODS) - 1) + 1):
            choice = rng.choice(CHOICES)
            while True:
                reply = request(port, "POST", f"/p/{token}/{pair}", f"choice={choice}".encode())
                if reply is not None:
                    break
                with ledger.lock:
                    ledger.retries += 1
                time.sleep(0.05)
            with ledger.lock:
                key = (token, pair)
                if reply[0] == 303:
                    if key in ledger.acknowledged:
                        ledger.doubly_acknowledged += 1
                    ledger.acknowledged[key] = choice
                elif reply[0] == 409 and key not in ledger.acknowledged:
                    ledger.found_recorded[key] = choice
                else:
                    ledger.unexpected.append(f"pair {pair} of {token}: {reply[0]}")
            if stop.is_set():
                return


def check(db, ledger):
    connection = sqlite3.connect(db)
    integrity = connection.execute("PRAGMA integrity_check").fetchone()[0]
    rows = connection.execute(
        "SELECT p.token, r.pair, r.choice FROM responses r JOIN participants p ON p.ordinal = r.participant").fetchall()
    participants = connection.execute("SELECT count(*) FROM participants").fetchone()[0]
    connection.close()
    stored = {}
    doubled = 0
    for token, pair, choice in rows:
        doubled += (token, pair) in stored
        stored[(token, pair)] = choice
    lost = [key for key in ledger.acknowledged if key not in stored]
    changed = [key for key, choice in {**ledger.found_recorded, **ledger.acknowledged}.items()
               if key in stored and stored[key] != choice]
    stray = [key for key in stored if key not in ledger.acknowledged and key not in ledger.found_recorded]
    missing_found = [key for key in ledger.found_recorded if key not in stored]
    return integrity, len(rows), participants, doubled, lost, changed, stray, missing_found


def main():
    binary = sys.argv[1]
    kills = int(sys.argv[2]) if len(sys.argv) > 2 else 25
    clients = int(sys.argv[3]) if len(sys.argv) > 3 else 8
    work = tempfile.mkdtemp(prefix="lipmotion-durability-")
    db = os.path.join(work, "responses.sqlite")
    server = Server(binary, make_test(work), db, free_port())
    server.start()
    port = int(server.command[-1])
    ledger = Ledger()
    stop = threading.Event()
    threads = [threading.Thread(target=participant, args=(port, ledger, random.Random(k), stop)) for k in range(clients)]
    begin = time.monotonic()
    for thread in threads:
        thread.start()
    killer = random.Random(2007)
    for _ in range(kills):
        time.sleep(killer.uniform(0.3, 1.5))
        server.kill()
        server.start()
    time.sleep(1)
    stop.set()
    for thread in threads:
        thread.join()
    server.stop()
    seconds = time.monotonic() - begin
    integrity, rows, participants, doubled, lost, changed, stray, missing_found = check(db, ledger)
    print(f"{kills} kill -9 in {seconds:.0f} s with {clients} clients: {len(ledger.acknowledged)} answers acknowledged, "
          f"{len(ledger.found_recorded)} found recorded on a retry after a kill, {ledger.retries} retries; "
          f"database: {rows} answers of {participants} participants, integrity {integrity}; "
          f"lost {len(lost)}, doubled {doubled + ledger.doubly_acknowledged}, changed {len(changed)}, "
          f"unaccounted {len(stray) + len(missing_found)}, unexpected replies {len(ledger.unexpected)}", flush=True)
    for line in ledger.unexpected[:5]:
        print("  unexpected:", line)
    failed = (integrity != "ok" or lost or doubled or ledger.doubly_acknowledged or changed or stray or missing_found
              or ledger.unexpected)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()

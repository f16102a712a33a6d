"""HRI server load benchmark (`make bench-hri`, issue 7): 20 websocket clients on loopback, one deliberately slow.

A private master under sim time (a /clock from this process at --rtf times real time); this process publishes what
the page watches at realistic sim-time rates: /map (a 200x200 OccupancyGrid with shelves and noise, 1 Hz, as
gmapping would), /amcl_pose (10 Hz), /task_manager/summary (1 Hz); the real hri_server node serves it to
--clients websocket clients that log in and subscribe like the page (map with "png" compression). One client reads
slowly through a 4 KiB socket buffer. Every few seconds the server's RSS and its per-client counters
(GET /api/diagnostics) are sampled. Prints a table of per-client rates (messages per sim second), drops, and the
server's RSS over time, and writes out/bench/hri.json. A benchmark, never a test: nothing here fails on a timing.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import socket
import sys
import threading
import time
import urllib.request

import numpy as np
import psutil

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)  # the workspace root, for tests.harness

from tests.harness.clock import ClockHelper  # noqa: E402
from tests.harness.master import PrivateMaster, free_port  # noqa: E402

TOPICS = {"/task_manager/summary": ("std_msgs/String", 1.0), "/amcl_pose": (
    "geometry_msgs/PoseWithCovarianceStamped", 10.0), "/map": ("nav_msgs/OccupancyGrid", 1.0)}
SAMPLE_PERIOD_S = 5.0   # wall


def make_map(rng, size):
    """A store-like grid: unknown outside, free floor, wall border, shelf rows, a few noisy cells."""
    grid = np.full((size, size), -1, dtype=np.int8)
    grid[10:-10, 10:-10] = 0
    grid[10, 10:-10] = grid[-11, 10:-10] = grid[10:-10, 10] = grid[10:-10, -11] = 100
    for row in range(30, size - 30, 20):
        grid[row:row + 4, 30:size - 30] = 100
    noise = rng.random((size, size)) < 0.01
    grid[noise & (grid == 0)] = 100
    return grid


class Publisher(threading.Thread):
    """Publishes the three topics at their sim-time rates, following the clock helper's sim time."""

    def __init__(self, rospy, clock, map_size, seed=7):
        super().__init__(name="bench-publisher", daemon=True)
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from nav_msgs.msg import OccupancyGrid
        from std_msgs.msg import String

        self.rospy, self.clock = rospy, clock
        self.rng = np.random.default_rng(seed)
        self.map_size = map_size
        self.types = {"summary": String, "pose": PoseWithCovarianceStamped, "map": OccupancyGrid}
        self.pubs = {"summary": rospy.Publisher("/task_manager/summary", String, queue_size=10, latch=True),
                     "pose": rospy.Publisher("/amcl_pose", PoseWithCovarianceStamped, queue_size=10),
                     "map": rospy.Publisher("/map", OccupancyGrid, queue_size=2, latch=True)}
        self.counts = {"summary": 0, "pose": 0, "map": 0}
        self.stop_event = threading.Event()
        self.sim_start = None

    def run(self):
        rospy = self.rospy
        due = {"summary": 0.0, "pose": 0.0, "map": 0.0}
        periods = {"summary": 1.0, "pose": 0.1, "map": 1.0}
        grid = make_map(self.rng, self.map_size)
        while not self.stop_event.is_set():
            sim = self.clock.now_s
            if self.sim_start is None:
                self.sim_start = sim
                due = {k: sim for k in due}
            for kind, when in due.items():
                if sim < when:
                    continue
                due[kind] = when + periods[kind]
                stamp = rospy.Time.from_sec(sim)
                if kind == "summary":
                    msg = self.types["summary"](data=json.dumps({"state": "INVENTORY", "stamp": sim, "items": int(sim),
                                                                 "battery": 0.8, "zone": "zone_1"}))
                elif kind == "pose":
                    msg = self.types["pose"]()
                    msg.header.stamp, msg.header.frame_id = stamp, "map"
                    msg.pose.pose.position.x = 5.0 + 3.0 * math.cos(sim / 30.0)
                    msg.pose.pose.position.y = 5.0 + 3.0 * math.sin(sim / 30.0)
                    msg.pose.pose.orientation.w = 1.0
                else:
                    flip = self.rng.integers(0, self.map_size, size=(50, 2))   # the map keeps being updated
                    grid[flip[:, 0], flip[:, 1]] = np.where(grid[flip[:, 0], flip[:, 1]] == 100, 0, 100)
                    msg = self.types["map"]()
                    msg.header.stamp, msg.header.frame_id = stamp, "map"
                    msg.info.resolution, msg.info.width, msg.info.height = 0.05, self.map_size, self.map_size
                    msg.info.origin.orientation.w = 1.0
                    msg.data = grid.ravel().tolist()
                self.pubs[kind].publish(msg)
                self.counts[kind] += 1
            self.stop_event.wait(0.002)


def login(url, username, password):
    req = urllib.request.Request(f"{url}/api/login", data=json.dumps({"username": username, "password": password})
                                 .encode(), headers={"content-type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as response:
        return json.load(response)["token"]


def get_json(url, token):
    req = urllib.request.Request(url, headers={"Authorization": f"Bearer {token}"})
    with urllib.request.urlopen(req, timeout=30) as response:
        return json.load(response)


class Client:
    def __init__(self, index, slow):
        self.index, self.slow = index, slow
        self.counts = {"summary": 0, "pose": 0, "map": 0}
        self.bytes = 0
        self.local = ""
        self.started = None
        self.errors = []
        self.first_map_checked = False


async def run_client(client, ws_url, token, stop, slow_read_s, clock):
    from websockets.asyncio.client import connect

    from advanrobot_hri import protocol

    host, port = ws_url.split("//")[1].split("/")[0].split(":")
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if client.slow:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect((host, int(port)))
    names = {"/task_manager/summary": "summary", "/amcl_pose": "pose", "/map": "map"}
    try:
        async with connect(ws_url, sock=sock, additional_headers={"Cookie": f"advanrobot_session={token}"},
                           max_size=None, max_queue=4 if client.slow else 64,
                           open_timeout=30) as ws:
            client.local = "%s:%d" % ws.local_address[:2]
            for topic, (type_name, _rate) in TOPICS.items():
                sub = {"op": "subscribe", "id": f"{client.index}-{topic}", "topic": topic, "type": type_name}
                if topic == "/map":
                    sub["compression"] = "png"
                await ws.send(json.dumps(sub))
            client.started = clock.now_s   # sim time of the subscriptions
            while not stop.is_set():
                try:
                    text = await asyncio.wait_for(ws.recv(), 1.0)
                except asyncio.TimeoutError:  # not the builtin TimeoutError before Python 3.11
                    continue
                client.bytes += len(text)
                head = text[:64]   # the server writes '{"op":"publish","topic":"...' compactly: no full parse
                if head.startswith('{"op": "png"'):
                    client.counts["map"] += 1
                    if not client.first_map_checked:   # decode one, as roslibjs would
                        inner = json.loads(protocol.png_decompress(json.loads(text)["data"]))
                        assert inner["topic"] == "/map" and len(inner["msg"]["data"]) > 0
                        client.first_map_checked = True
                elif head.startswith('{"op":"publish","topic":"'):
                    client.counts[names[head[25:].split('"', 1)[0]]] += 1
                else:
                    client.errors.append(text[:300])
                if client.slow:
                    await asyncio.sleep(slow_read_s)
    except Exception as exc:
        client.errors.append(repr(exc))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sim-minutes", type=float, default=10.0)
    parser.add_argument("--rtf", type=float, default=5.0, help="sim seconds per wall second")
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--map-size", type=int, default=200, help="cells per side")
    parser.add_argument("--slow-read-s", type=float, default=0.05, help="the slow client's pause per message [s]")
    parser.add_argument("--out", default=os.path.join(ROOT, "out", "bench", "hri.json"))
    args = parser.parse_args(argv)

    master = PrivateMaster()
    master.start()
    os.environ.update({k: v for k, v in master.env().items() if k.startswith("ROS_")})
    os.environ.pop("ROS_IP", None)
    server_proc = None
    try:
        import rospy

        from advanrobot_hri.users import write_demo_users

        rospy.init_node("hri_bench", anonymous=True, disable_signals=True)
        rospy.set_param("/use_sim_time", True)
        clock = ClockHelper(rtf=args.rtf, rate_hz=200.0).start()
        work = master.work_dir
        users_file = os.path.join(work, "users.yaml")
        write_demo_users(users_file)
        port = free_port()
        url = f"http://127.0.0.1:{port}"
        server_proc = master.spawn([sys.executable, os.path.join(ROOT, "src/advanrobot_hri/nodes/hri_server"),
                                    f"_port:={port}", f"_users_file:={users_file}",
                                    f"_db_path:={os.path.join(work, 'tasks.sqlite')}",
                                    f"_settings_file:={os.path.join(work, 'settings.yaml')}"], name="hri_server")
        deadline = time.monotonic() + 60
        while True:
            try:
                urllib.request.urlopen(f"{url}/openapi.json", timeout=2).close()
                break
            except OSError:
                if time.monotonic() > deadline or not server_proc.running():
                    raise RuntimeError(f"hri_server did not start:\n{server_proc.log_tail()}") from None
                time.sleep(0.2)
        server = psutil.Process(server_proc.pid)
        admin = login(url, "admin", "admin-demo")
        tokens = [login(url, "operator", "operator-demo") for _ in range(args.clients)]
        publisher = Publisher(rospy, clock, args.map_size)
        publisher.start()

        clients = [Client(i, slow=(i == args.clients - 1)) for i in range(args.clients)]
        stop = threading.Event()
        samples = []
        ws_url = f"ws://127.0.0.1:{port}/rosbridge"

        def sample(sim_s):
            try:
                diag = get_json(f"{url}/api/diagnostics", admin)["server"]
            except OSError as exc:   # a loaded machine: note the miss, keep going
                print(f"sample at sim {sim_s:.0f} s: the server did not answer ({exc})", file=sys.stderr)
                return
            samples.append({"wall_s": round(time.monotonic() - t0, 1), "sim_s": round(sim_s, 1),
                            "rss_mb": round(server.memory_info().rss / 2 ** 20, 1),
                            "cpu_percent": server.cpu_percent(None), "bench_cpu_percent": bench_proc.cpu_percent(None),
                            "load_1min": round(os.getloadavg()[0], 1), "queued_bytes": diag["queued_bytes"],
                            "dropped": diag["dropped"], "clients": diag["clients"],
                            "per_client": {c["peer"]: c for c in diag["per_client"]}})

        async def drive():
            tasks = [asyncio.create_task(run_client(c, ws_url, t, stop, args.slow_read_s, clock))
                     for c, t in zip(clients, tokens)]
            sim_end = clock.now_s + args.sim_minutes * 60.0
            next_sample = time.monotonic()
            while clock.now_s < sim_end:
                if time.monotonic() >= next_sample:
                    await asyncio.get_running_loop().run_in_executor(None, sample, clock.now_s - sim_start)
                    next_sample = time.monotonic() + SAMPLE_PERIOD_S
                await asyncio.sleep(0.2)
            await asyncio.get_running_loop().run_in_executor(None, sample, clock.now_s - sim_start)
            end["sim"], end["wall"] = clock.now_s, time.monotonic()
            publisher.counts_at_end = dict(publisher.counts)
            for c in clients:
                c.final_counts = dict(c.counts)
            stop.set()
            await asyncio.gather(*tasks)

        end = {}
        bench_proc = psutil.Process()   # the clients' side: if it lags, the server sees slow readers
        bench_proc.cpu_percent(None)
        server.cpu_percent(None)
        t0 = time.monotonic()
        sim_start = clock.now_s
        asyncio.run(drive())
        wall_s = end["wall"] - t0
        sim_s = end["sim"] - sim_start
        publisher.stop_event.set()
        publisher.join(5)
        clock.stop()
    finally:
        if server_proc is not None:
            server_proc.stop()
        master.stop()

    final = samples[-1]["per_client"]
    published = {k: v / sim_s for k, v in publisher.counts_at_end.items()}
    rows = []
    for c in clients:
        active_sim_s = end["sim"] - c.started if c.started else float("nan")
        server_side = final.get(c.local, {})
        counts = getattr(c, "final_counts", c.counts)
        rows.append({"client": c.index, "slow": c.slow, "local": c.local,
                     **{f"{k}_per_sim_s": round(v / active_sim_s, 3) for k, v in counts.items()},
                     "received": sum(counts.values()), "bytes": c.bytes,
                     "server_sent": server_side.get("sent"), "server_dropped": server_side.get("dropped"),
                     "errors": [str(e)[:200] for e in c.errors[:3]]})
    fast = [r for r in rows if not r["slow"]]
    ratio = {k: min(r[f"{k}_per_sim_s"] for r in fast) / published[k] for k in published}
    rss = [s["rss_mb"] for s in samples]
    settle = max(1, len(rss) // 5)
    result = {"sim_s": round(sim_s, 1), "wall_s": round(wall_s, 1), "rtf": args.rtf, "clients": args.clients,
              "map_size": args.map_size, "published_per_sim_s": {k: round(v, 3) for k, v in published.items()},
              "fast_min_rate_fraction": {k: round(v, 3) for k, v in ratio.items()},
              "rss_mb": {"first": rss[0], "after_settling": rss[settle], "max": max(rss), "last": rss[-1]},
              "clients_table": rows,
              "samples": [{k: v for k, v in s.items() if k != "per_client"} for s in samples]}
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1)

    print(f"\nHRI server load: {args.clients} clients ({args.clients - 1} fast, 1 slow), {sim_s:.0f} s sim time in "
          f"{wall_s:.0f} s wall (rtf {args.rtf}), map {args.map_size}x{args.map_size} png")
    print("published per sim s: " + ", ".join(f"{k} {v:.2f}" for k, v in published.items()))
    print(f"{'client':>6} {'kind':>4} {'summary/s':>9} {'pose/s':>7} {'map/s':>6} {'recv':>6} {'MB':>7} "
          f"{'srv sent':>8} {'dropped':>7}")
    for r in rows:
        print(f"{r['client']:>6} {'slow' if r['slow'] else 'fast':>4} {r['summary_per_sim_s']:>9.2f} "
              f"{r['pose_per_sim_s']:>7.2f} {r['map_per_sim_s']:>6.2f} {r['received']:>6} {r['bytes'] / 2**20:>7.1f} "
              f"{r['server_sent'] if r['server_sent'] is not None else '-':>8} "
              f"{r['server_dropped'] if r['server_dropped'] is not None else '-':>7}"
              + (f"  errors: {r['errors']}" if r["errors"] else ""))
    print(f"\n{'wall s':>7} {'sim s':>7} {'RSS MB':>7} {'CPU %':>6} {'bench %':>7} {'load':>5} {'queued KB':>9} "
          f"{'dropped':>8} {'clients':>7}")
    for s in samples:
        print(f"{s['wall_s']:>7.0f} {s['sim_s']:>7.0f} {s['rss_mb']:>7.1f} {s['cpu_percent']:>6.0f} "
              f"{s['bench_cpu_percent']:>7.0f} {s['load_1min']:>5.1f} {s['queued_bytes'] / 1024:>9.0f} "
              f"{s['dropped']:>8} {s['clients']:>7}")
    print("\nfast clients' slowest rate / published rate: " + ", ".join(f"{k} {v:.2f}" for k, v in ratio.items()))
    print(f"server RSS: {rss[0]} MB at start, {rss[settle]} MB after settling, max {max(rss)} MB, last {rss[-1]} MB")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of rfid_driven_nav: the core in-process, the node through ROS, memory for 100,000 EPCs.

Prints a table and writes out/bench/nav.json. Never a test: numbers depend on the machine.

  tools/run python bench/nav/bench_nav.py [--quick]

Through ROS the node runs against a private master (tests/harness/master.py). Throughput: batches
are published as fast as the publisher allows and timed until /rfid_nav/state reports them all
processed. Latency: batches alternate between a dense one (new EPCs, R >> th_twist -> TWIST) and a
duplicates-only one stamped later than the window (R = 0 -> JOURNEY), so every batch flips the state;
the latency is the wall time from publish() to the NavControlState that reflects the batch.
"""
import argparse
import json
import os
import pathlib
import statistics
import sys
import tempfile
import threading
import time
import tracemalloc
import warnings

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from rfid_driven_nav.config import NavConfig  # noqa: E402
from rfid_driven_nav.control import NavControl  # noqa: E402
from rfid_driven_nav.reads import Read  # noqa: E402
from rfid_driven_nav.store import InventoryStore  # noqa: E402


def epc(i):
    return f"3034{i:020X}"


def synthetic_batches(n_reads, distinct, batch_size, reads_per_s):
    """Reads at `reads_per_s`, every EPC read n_reads / distinct times, new EPCs spread over the run."""
    batches, batch = [], []
    for k in range(n_reads):
        stamp = 1000.0 + k / reads_per_s
        # the k-th read is EPC k // repeats for the first pass, so new EPCs keep coming in
        batch.append(Read(epc((k * 7919) % distinct if k >= distinct else k), stamp, "reader_1", 1, "antenna_1_1",
                          -60.0))
        if len(batch) == batch_size:
            batches.append(batch)
            batch = []
    if batch:
        batches.append(batch)
    return batches


def bench_core(n_reads, distinct):
    config = NavConfig(th_twist=16.0, th_journey=8.0, window_s=1.0)
    batches = synthetic_batches(n_reads, distinct, 100, 10_000.0)
    control = NavControl(config, now_s=1000.0)
    changes = 0
    t0 = time.perf_counter()
    for batch in batches:
        _new, change = control.process(batch, batch[-1].stamp)
        changes += change is not None
    core_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        store = InventoryStore(os.path.join(tmp, "bench.sqlite")).open()
        control = NavControl(config, now_s=1000.0)
        t0 = time.perf_counter()
        for batch in batches:
            new, _change = control.process(batch, batch[-1].stamp)
            store.record([(r, (0.0, 0.0, 0.0)) for r in new], batch)
        with_store_s = time.perf_counter() - t0
        store.close()
    return {"reads": n_reads, "distinct_epcs": distinct, "batches": len(batches), "state_changes": changes,
            "core_reads_per_s": n_reads / core_s, "core_with_store_reads_per_s": n_reads / with_store_s}


def bench_memory(distinct):
    """Peak traced memory of the control holding `distinct` EPCs, all inside the window (worst case)."""
    epcs = [epc(i) for i in range(distinct)]  # the strings themselves come from messages; counted below too
    tracemalloc.start()
    base, _ = tracemalloc.get_traced_memory()
    control = NavControl(NavConfig(window_s=1e6), now_s=0.0)
    for start in range(0, distinct, 100):
        control.process([Read(e, 1.0 + start * 1e-4) for e in epcs[start:start + 100]], now_s=1.0 + start * 1e-4)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    strings = sum(sys.getsizeof(e) for e in epcs)
    assert control.inventory_size == distinct
    return {"distinct_epcs": distinct, "control_mb": (current - base) / 1e6, "peak_mb": (peak - base) / 1e6,
            "control_plus_epc_strings_mb": (current - base + strings) / 1e6}


class StateWatch:
    def __init__(self):
        self.cond = threading.Condition()
        self.last = None
        self.events = []  # (wall time, msg)

    def __call__(self, msg):
        now = time.perf_counter()
        with self.cond:
            self.last = msg
            self.events.append((now, msg))
            self.cond.notify_all()

    def wait(self, predicate, timeout_s):
        deadline = time.monotonic() + timeout_s
        with self.cond:
            while not (self.last is not None and predicate(self.last)):
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self.cond.wait(left)
            return self.last


def bench_ros(n_reads, latency_batches, store_dir):
    from tests.harness.master import PrivateMaster

    master = PrivateMaster(tempfile.mkdtemp(prefix="bench-nav-")).start()
    os.environ.update({k: v for k, v in master.env().items()
                       if k in ("ROS_MASTER_URI", "ROS_HOSTNAME", "ROS_LOG_DIR", "ROS_HOME")})
    os.environ.pop("ROS_IP", None)
    node = None
    try:
        node = master.spawn(["rosrun", "rfid_driven_nav", "rfid_driven_nav", "_start_active:=true", "_th_twist:=200.0",
                             "_th_journey:=0.0", "_window_s:=0.01", "_start_in_twist:=false", "_state_rate_hz:=50.0",
                             "_max_twist_s:=1000.0", "_max_stamp_ahead_s:=5.0", f"_store_dir:={store_dir}"],
                            name="rfid_driven_nav")
        import rospy

        from advanrobot_msgs.msg import NavControlState, TagRead, TagReadArray

        sys.setswitchinterval(0.0005)  # as the node does: the state callback thread gets the GIL promptly
        rospy.init_node("bench_nav", anonymous=True, disable_signals=True)
        watch = StateWatch()
        rospy.Subscriber("/rfid_nav/state", NavControlState, watch, tcp_nodelay=True)
        with warnings.catch_warnings():  # synchronous publishing on purpose: no publisher-thread hop in the latency
            warnings.simplefilter("ignore", SyntaxWarning)
            pub = rospy.Publisher("/rfid/reads", TagReadArray, queue_size=None, tcp_nodelay=True)
        deadline = time.monotonic() + 30
        while (watch.last is None or pub.get_num_connections() == 0) and time.monotonic() < deadline:
            time.sleep(0.05)
        if watch.last is None:
            raise RuntimeError(f"the node did not come up:\n{node.log_tail()}")

        def make(epcs, stamp):
            msg = TagReadArray()
            msg.header.stamp = stamp
            msg.reads = [TagRead(stamp=stamp, epc=e, reader="reader_1", antenna=1, antenna_frame="antenna_1_1",
                                 rssi=-60.0) for e in epcs]
            return msg

        # throughput: 100-read batches, 1 new EPC in 10, as fast as the publisher goes
        batch_size = 100
        msgs = []
        for b in range(n_reads // batch_size):
            base = b * batch_size
            msgs.append([f"T{(base + i) // 10:023d}" for i in range(batch_size)])
        stamp = rospy.Time.now()
        prepared = [make(epcs, stamp) for epcs in msgs]
        start_total = watch.last.total_reads
        t0 = time.perf_counter()
        for msg in prepared:
            pub.publish(msg)
        last = watch.wait(lambda m: m.total_reads >= start_total + n_reads, 300)
        elapsed = time.perf_counter() - t0
        if last is None:
            raise RuntimeError("the node did not report all throughput reads")
        throughput = n_reads / elapsed

        # latency: alternate dense (TWIST) and duplicate-only (JOURNEY) batches at 50 batches/s
        latencies = []
        by_kind = {NavControlState.TWIST: [], NavControlState.JOURNEY: []}
        counter = 0
        dense_size = 200
        warmup = 10
        for k in range(latency_batches + warmup):
            now = rospy.Time.now()
            if k % 2 == 0:
                epcs = [f"L{counter + i:023d}" for i in range(dense_size // 2)] * 2  # 100 new + 100 duplicates
                counter += dense_size // 2
                want = NavControlState.TWIST
            else:
                epcs = [f"L{counter - 1:023d}"] * dense_size  # duplicates stamped 20 ms later: window empties
                want = NavControlState.JOURNEY
            msg = make(epcs, now)
            expected_total = watch.last.total_reads + len(epcs)
            t_pub = time.perf_counter()
            pub.publish(msg)
            got = watch.wait(lambda m, w=want, n=expected_total: m.state == w and m.total_reads >= n, 5)
            if got is None:
                raise RuntimeError(f"no state {want} after batch {k}:\n{node.log_tail()}")
            t_got = next(t for t, m in reversed(watch.events) if m is got)
            if k >= warmup:  # the first batches also pay for connection set-up and first-call costs
                latencies.append((t_got - t_pub) * 1e3)
                by_kind[want].append((t_got - t_pub) * 1e3)
            time.sleep(max(0.0, 0.02 - (time.perf_counter() - t_pub)))
        latencies.sort()
        rss_mb = None
        try:
            import psutil

            proc = psutil.Process(node.pid)
            rss_mb = max([p.memory_info().rss for p in [proc, *proc.children(recursive=True)]]) / 1e6
        except (ImportError, OSError):
            pass
        rospy.signal_shutdown("bench over")
        return {"reads": n_reads, "batch_size": batch_size, "node_reads_per_s": throughput,
                "latency_batches": latency_batches, "latency_batch_reads": dense_size,
                "latency_p50_ms": statistics.median(latencies),
                "latency_p99_ms": latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))],
                "latency_max_ms": latencies[-1], "node_rss_mb": rss_mb,
                "latency_p50_ms_to_twist_new_epcs": statistics.median(by_kind[NavControlState.TWIST]),
                "latency_p50_ms_to_journey_duplicates": statistics.median(by_kind[NavControlState.JOURNEY])}
    finally:
        if node is not None:
            node.stop()
        master.stop()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller runs (a smoke test of the bench)")
    parser.add_argument("--out", default=str(ROOT / "out" / "bench" / "nav.json"))
    args = parser.parse_args()
    scale = 10 if args.quick else 1
    results = {"machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0],
                           "load_average_1_5_15min_at_start": os.getloadavg()},
               "core": bench_core(1_000_000 // scale, 100_000 // scale),
               "memory": bench_memory(100_000)}
    with tempfile.TemporaryDirectory() as store_dir:
        results["ros"] = bench_ros(100_000 // scale, 400 // scale, store_dir)
    core, mem, ros = results["core"], results["memory"], results["ros"]
    rows = [
        ("core reads/s in-process", f"{core['core_reads_per_s']:,.0f}", ">= 50,000"),
        ("core + SQLite store reads/s", f"{core['core_with_store_reads_per_s']:,.0f}", "(info)"),
        ("node reads/s through ROS", f"{ros['node_reads_per_s']:,.0f}", ">= 10,000"),
        ("decision latency p50 [ms]", f"{ros['latency_p50_ms']:.2f}", ""),
        ("decision latency p99 [ms]", f"{ros['latency_p99_ms']:.2f}", "< 5"),
        ("decision latency max [ms]", f"{ros['latency_max_ms']:.2f}", ""),
        ("memory, 100,000 EPCs (control) [MB]", f"{mem['control_mb']:.1f}", "< 100"),
        ("memory, incl. EPC strings [MB]", f"{mem['control_plus_epc_strings_mb']:.1f}", "< 100"),
        ("node RSS after the ROS runs [MB]", "-" if ros["node_rss_mb"] is None else f"{ros['node_rss_mb']:.0f}", ""),
    ]
    width = max(len(r[0]) for r in rows)
    print(f"| {'measure':<{width}} | value | aim |")
    print(f"|{'-' * (width + 2)}|---|---|")
    for name, value, aim in rows:
        print(f"| {name:<{width}} | {value} | {aim} |")
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

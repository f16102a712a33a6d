"""Benchmark of the QR zone decoding: success of the first pass alone and of both passes on rendered codes with
blur, rotation and size, plus decode time. Prints a table and writes JSON (default out/bench/mission_manager_qr.json).

    tools/run python -m mission_manager.qr_bench [--out PATH]
"""
import argparse
import json
import os
import time

import cv2
import numpy as np

from mission_manager.mock import render_qr
from mission_manager.qr import QrDecoder

PAYLOAD = "ADVANROBOT:demo_store:zone_2"


def run(blurs=(0.0, 1.0, 2.0, 3.0, 4.0), angles=(0.0, 30.0, 60.0), sizes_px=(80, 120, 200), noise_std=4.0, seed=0):
    rng = np.random.default_rng(seed)
    decoder, plain = QrDecoder(), cv2.QRCodeDetector()
    rows = []
    for size in sizes_px:
        for blur in blurs:
            first = both = 0
            times = []
            for angle in angles:
                image = render_qr(PAYLOAD, code_px=size, angle_deg=angle, blur_sigma=blur).astype(np.int16)
                image = np.clip(image + rng.normal(0.0, noise_std, image.shape), 0, 255).astype(np.uint8)
                first += plain.detectAndDecode(image)[0] == PAYLOAD
                t0 = time.perf_counter()
                reading, _ = decoder.decode(image)
                times.append(time.perf_counter() - t0)
                both += reading is not None and reading.payload == PAYLOAD
            rows.append({"code_px": size, "blur_sigma_px": blur, "images": len(angles), "first_pass_ok": first,
                         "two_pass_ok": both, "mean_decode_ms": round(1000.0 * float(np.mean(times)), 2)})
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/bench/mission_manager_qr.json")
    args = parser.parse_args(argv)
    rows = run()
    print(f"{'code px':>8} {'blur px':>8} {'first pass':>11} {'two passes':>11} {'decode ms':>10}")
    for r in rows:
        print(f"{r['code_px']:>8} {r['blur_sigma_px']:>8.1f} {r['first_pass_ok']:>7}/{r['images']:<3} "
              f"{r['two_pass_ok']:>7}/{r['images']:<3} {r['mean_decode_ms']:>10.2f}")
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w") as f:
        json.dump({"payload": PAYLOAD, "angles_deg": [0, 30, 60], "noise_std": 4.0, "rows": rows}, f, indent=1)
    print(f"written {args.out}")


if __name__ == "__main__":
    main()

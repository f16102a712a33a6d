#!/usr/bin/env python3
"""Test-only launcher: mission_manager on a fresh temporary copy of a site, with recorded zones.

The mission manager loads its site at start and writes its state (site_state.yaml, tuning history) into the site
folder, so a rostest cannot point it at a folder of the source or install space. This node copies the site.yaml
of `--site`, installs each `--zone NAME MAP_YAML WAYPOINTS_YAML` as zones/NAME/{map.yaml, map.pgm, waypoints.yaml}
(a recorded zone), runs mission_manager's main() with `~site_dir` set to the copy and removes it at exit.
Remaining arguments (`_param:=value`, `__name:=...`) go to the node as usual.
"""
import argparse
import os
import shutil
import sys
import tempfile

import yaml


def make_site(site, zones, root):
    shutil.copy(os.path.join(site, "site.yaml"), os.path.join(root, "site.yaml"))
    for name, map_yaml, waypoints_yaml in zones:
        zone_dir = os.path.join(root, "zones", name)
        os.makedirs(zone_dir)
        with open(map_yaml) as f:
            map_meta = yaml.safe_load(f)
        image = os.path.join(os.path.dirname(map_yaml), map_meta["image"])
        shutil.copy(image, os.path.join(zone_dir, "map.pgm"))
        map_meta["image"] = "map.pgm"
        with open(os.path.join(zone_dir, "map.yaml"), "w") as f:
            yaml.safe_dump(map_meta, f)
        shutil.copy(waypoints_yaml, os.path.join(zone_dir, "waypoints.yaml"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--site", required=True, help="folder of the site.yaml to copy")
    parser.add_argument("--zone", nargs=3, action="append", default=[], metavar=("NAME", "MAP_YAML", "WAYPOINTS"))
    args, rest = parser.parse_known_args()
    root = tempfile.mkdtemp(prefix="advanrobot_rostest_site_")
    try:
        make_site(args.site, args.zone, root)
        sys.argv = [sys.argv[0], *rest, f"_site_dir:={root}"]
        from mission_manager.node import main as mission_manager_main

        mission_manager_main()
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()

"""One llrp_reader node per entry of a readers YAML list, started through the roslaunch API.

roslaunch XML cannot loop over a YAML list, so `launch/readers.launch` runs this launcher, which turns the list
into a launch description (one <node> per reader, its parameters inline) and runs it as a child launch; the
nodes stop when the launcher stops. The YAML (config/readers.yaml is the template):

    defaults: {session: 2, tx_power_dbm: 30.0}      # optional, applied to every reader
    readers:
      - {name: reader_1, host: 192.0.2.11, ports: [1, 2, 3, 4]}   # `ports` is an alias of `antennas`
"""
import sys
from xml.sax.saxutils import quoteattr

import yaml

from rfid_reader.config import ConfigError, config_from_params


def reader_params(readers_doc):
    """The YAML document -> list of per-reader parameter dicts, each validated; ConfigError names the entry."""
    if not isinstance(readers_doc, dict) or not isinstance(readers_doc.get("readers"), list):
        raise ConfigError("readers YAML: needs a top-level `readers:` list (see config/readers.yaml)")
    defaults = readers_doc.get("defaults") or {}
    if not isinstance(defaults, dict):
        raise ConfigError("readers YAML: `defaults` must be a map of parameters")
    out, names = [], set()
    for i, entry in enumerate(readers_doc["readers"]):
        if not isinstance(entry, dict):
            raise ConfigError(f"readers YAML: entry {i} must be a map with at least name and host")
        params = dict(defaults)
        params.update(entry)
        if "ports" in params:
            params["antennas"] = params.pop("ports")
        params.setdefault("name", f"reader_{i + 1}")
        try:
            config_from_params(params)
        except ConfigError as exc:
            raise ConfigError(f"readers YAML entry {i} ({params.get('name')}): {exc}") from None
        if params["name"] in names:
            raise ConfigError(f"readers YAML: reader name {params['name']!r} appears twice")
        names.add(params["name"])
        out.append(params)
    return out


def launch_xml(readers_doc, namespace="rfid", respawn_delay_s=10.0):
    """A roslaunch XML string with one llrp_reader per reader; respawned if it cannot reach its reader."""
    nodes = []
    for params in reader_params(readers_doc):
        body = yaml.safe_dump(params, default_flow_style=False)
        nodes.append(
            f'  <node pkg="rfid_reader" type="llrp_reader" name={quoteattr(params["name"])} '
            f'ns={quoteattr(namespace)} output="screen" respawn="true" respawn_delay="{respawn_delay_s:g}">\n'
            f"    <rosparam>\n{body}    </rosparam>\n  </node>")
    return "<launch>\n" + "\n".join(nodes) + "\n</launch>\n"


def main(argv=None):
    """Usage: readers_launcher READERS_YAML [NAMESPACE]; returns the exit code."""
    import roslaunch  # the ROS-only part stays here
    import rospy

    args = rospy.myargv(argv if argv is not None else sys.argv)[1:]
    if not args:
        print("usage: readers_launcher READERS_YAML [NAMESPACE]", file=sys.stderr)
        return 2
    try:
        with open(args[0]) as f:
            xml = launch_xml(yaml.safe_load(f), namespace=args[1] if len(args) > 1 else "rfid")
    except (OSError, yaml.YAMLError, ConfigError) as exc:
        print(f"readers_launcher: {exc}", file=sys.stderr)
        return 2
    uuid = roslaunch.rlutil.get_or_generate_uuid(None, False)
    parent = roslaunch.parent.ROSLaunchParent(uuid, [], roslaunch_strs=[xml])
    parent.start()
    try:
        parent.spin()
    finally:
        parent.shutdown()
    return 0

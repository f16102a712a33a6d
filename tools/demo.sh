#!/usr/bin/env bash
# The main job. The whole demo mission is delivered by its own issue; until then say so plainly.
echo "make demo: the demo mission (recognition, inventory, assessment, location on demo_store) is not built yet." >&2
echo "It is tracked as its own issue; 'make test' runs everything that exists today." >&2
exit 3

# Outcome of one zone in a mission.
string zone                   # zone name
bool selected                 # true: inventoried (waypoints dispatched); false: crossed to its end
string status                 # SUCCEEDED, SKIPPED, CANCELLED, FAILED
# What was found here (the rule: inventory_assessment.zone_result, the same in every tool)
uint32 items                  # the zone's own items (items_own); items_raw when filter is "none" [items]
string filter                 # products, expected or none (none: the raw items are not the zone's stock)
uint32 items_raw              # distinct EPCs read while in this zone [items]
uint32 items_own              # of them, the zone's own by its site filter; 0 when filter is "none" [items]
uint32 items_other            # of them, items of other zones seen from here; 0 when filter is "none" [items]
int32 expected                # items of the zone's expected list; -1 when it has none [items]
int32 found                   # of them, among the own items; -1 when no expected list [items]
float64 accuracy              # 100 found / expected [%]; NaN when no expected list
string[] epcs                 # the raw items (EPC hex), recorded by the task manager
string filter_spec            # the zone's filter as JSON ({"products": [...], "expected": [...]}), recorded with them
uint32 waypoints_total        # waypoints of the zone [count]
uint32 waypoints_reached      # reached on purpose [count]
uint32 waypoints_passed       # passed within radius on the way to another [count]
uint32 waypoints_skipped      # skipped after a timeout or an abort [count]
float32 duration              # time spent in the zone [s]
float32 distance              # distance travelled in the zone [m]
string message                # human-readable detail

# Outcome of one zone in a mission.
string zone                   # zone name
bool selected                 # true: inventoried (waypoints dispatched); false: crossed to its end
string status                 # SUCCEEDED, SKIPPED, CANCELLED, FAILED
uint32 items                  # distinct EPCs first identified while in this zone [items]
uint32 waypoints_total        # waypoints of the zone [count]
uint32 waypoints_reached      # reached on purpose [count]
uint32 waypoints_passed       # passed within radius on the way to another [count]
uint32 waypoints_skipped      # skipped after a timeout or an abort [count]
float32 duration              # time spent in the zone [s]
float32 distance              # distance travelled in the zone [m]
string message                # human-readable detail

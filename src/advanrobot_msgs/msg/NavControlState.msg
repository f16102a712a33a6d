# State of the RFID-driven navigation control (thesis Algorithm 2, section 4.3.2).
uint8 JOURNEY=0       # goal-based navigation proceeds
uint8 TWIST=1         # navigation interrupted; the base stops (and twists in place when enabled)
uint8 DISABLED=2      # control switched off (configuration A of Table 5.3): navigation never interrupted

Header header             # stamp: time of the decision [s]
uint8 state               # one of JOURNEY, TWIST, DISABLED
float32 new_read_rate     # R = |N| / T, rate of new identifications over the window [items/s]
float32 window            # T, width of the time window of new identifications [s]
float32 th_twist          # upper threshold: R above it switches to TWIST [items/s]
float32 th_journey        # lower threshold: R below it switches to JOURNEY [items/s]
uint32 inventory_size     # |I|, number of distinct EPCs identified so far [items]
uint32 window_new_reads   # |N|, new identifications inside the window [items]
uint64 total_reads        # all reads processed, duplicates included [reads]
float32 time_in_state     # time since the last state change [s]
string reason             # why the control is in this state, e.g. "R=3.0 > th_twist=1.0"

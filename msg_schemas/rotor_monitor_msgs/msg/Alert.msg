# An alert raised, changed or cleared by the monitor (published on every level change).
uint8 OK=0
uint8 WARN=1
uint8 ERROR=2
uint8 STALE=3

std_msgs/Header header
uint8 level                       # level of this alert now (OK when it cleared)
uint8 overall_level               # overall monitor level after this change
string concern                    # critical_speed_proximity, stability, speed_input
string code                       # e.g. CRITICAL_PROXIMITY, CRITICAL_TRANSIT, STALE_INPUT
bool active
string message                    # human-readable
float64 speed_rad_s
bool has_critical
CriticalSpeed critical            # the critical speed concerned
bool has_mode
WhirlMode mode                    # the mode concerned
float64 margin_pct                # actual separation margin
float64 required_margin_pct
float64 time_to_critical_s        # predicted time to enter the ERROR band (NaN: none predicted)
float64 dwell_s                   # time spent inside the band so far

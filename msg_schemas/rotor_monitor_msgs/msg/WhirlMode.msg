# One whirl mode of the rotor at one spin speed (an eigenvalue of the state matrix, Im > 0).
int32 branch                  # tracked branch id of the Campbell diagram (-1: not tracked)
float64 frequency_rad_s       # damped natural (whirl) frequency
float64 frequency_hz
float64 damping_ratio         # -Re(lambda) / |lambda|
float64 log_decrement         # -2 pi Re(lambda) / Im(lambda); < 0 is unstable
float64 real_part_1_s         # Re(lambda), 1/s
string whirl                  # forward, backward, mixed, degenerate
float64 nearest_order         # watched excitation order whose line n x speed is nearest this mode
float64 order_separation_pct  # |frequency - n x speed| / (n x speed) in percent

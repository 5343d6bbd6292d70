# A critical speed: a spin speed where a branch's whirl frequency equals order x spin speed.
float64 speed_rad_s
float64 speed_rpm
float64 order                 # 1 = synchronous (unbalance), 2 = misalignment, vane count = vane pass
string order_label            # e.g. "1x unbalance"
int32 branch
string whirl                  # forward, backward, mixed
float64 frequency_rad_s
float64 damping_ratio
float64 log_decrement
float64 amplification_factor  # AF = 1 / (2 zeta)
float64 required_margin_pct   # API 684 separation margin (0 when AF < 2.5: critically damped)
float64 actual_margin_pct     # |speed - critical| / speed in percent at the running speed (NaN if not applicable)

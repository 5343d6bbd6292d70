# Linearised bearing at the running speed: film force on the journal f = -K q - C q_dot (fixed x, y frame).
int32 node
string model
float64 eccentricity_ratio    # NaN for linear / table models
float64 attitude_angle_rad    # NaN for linear / table models
float64 static_load_n
float64 kxx_n_m
float64 kxy_n_m
float64 kyx_n_m
float64 kyy_n_m
float64 cxx_n_s_m
float64 cxy_n_s_m
float64 cyx_n_s_m
float64 cyy_n_s_m

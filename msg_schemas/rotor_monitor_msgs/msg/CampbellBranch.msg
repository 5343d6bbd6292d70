# One tracked mode branch of a Campbell diagram: values per speed of the grid (NaN where absent).
int32 id
string whirl
float64[] frequency_rad_s
float64[] damping_ratio
float64[] log_decrement

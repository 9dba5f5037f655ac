description: fuzzy supervisor, Table V case 1 (thesis §7.3)
type: fuzzy
case: case1
speed_limit_deg_s: 135

description: fuzzy supervisor, Table V case 2 (thesis §7.3)
type: fuzzy
case: case2
speed_limit_deg_s: 135

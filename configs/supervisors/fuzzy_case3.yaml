description: fuzzy supervisor, Table V case 3 (thesis §7.3)
type: fuzzy
case: case3
speed_limit_deg_s: 135

description: fuzzy supervisor, Table V case 4 (thesis §7.3)
type: fuzzy
case: case4
speed_limit_deg_s: 135

description: NOT CAUSAL - the best gamma schedule of the maneuver known in advance (CMA-ES over a piecewise-constant log-gamma schedule; supervisors/oracle.py), a bound for the causal supervisors
type: oracle
segments: 12
budget: 1200

description: fixed weight gamma = 1e-3 (thesis Chapter 6 set)
type: fixed
gamma: 1.0e-3

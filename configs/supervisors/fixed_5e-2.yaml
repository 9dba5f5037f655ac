description: fixed weight gamma = 5e-2 (thesis Chapter 6 set)
type: fixed
gamma: 5.0e-2

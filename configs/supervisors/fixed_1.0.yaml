description: fixed weight gamma = 1.0 (thesis Chapter 6 set)
type: fixed
gamma: 1.0

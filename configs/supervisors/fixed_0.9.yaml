description: fixed weight gamma = 0.9 (thesis Chapter 6 set)
type: fixed
gamma: 0.9

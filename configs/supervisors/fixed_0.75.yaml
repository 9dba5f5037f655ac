description: fixed weight gamma = 0.75 (thesis Chapter 6 set)
type: fixed
gamma: 0.75

experiment: {trials: 1}
methods:
  - {name: random, planner: none}
  - random

out: results/testbed/readings_of_eq7
samplers:
- hacl
- hacl:weight_rule=bump
- hacl:weight_rule=paper
- grid_adaptive
seeds: 3
num_envs: 1024
iterations: 150
grid:
  limits:
  - 7.0
  - 1.0
  - 4.0
  bins:
  - 20
  - 10
  - 20
  initial:
  - 1.0
  - 0.5
  - 1.0
  step:
  - 0.5
  - 0.5
  - 0.5
  reverse_vx_limit: null
learner:
  learning_rate: 0.1
  spread_cells: 1.0
  frontier_competence: 0.3
  harm: 0.003
  noise: 0.05
  initial_competence: 0.9

# RL Zoo hyperparameters of CPG+RevDE (the paper's settings) for every ModBot robot.
#   python -m baselines.rl_zoo --algo revde --env ModBot-Spider-v0
# n_timesteps: 1000 evaluations of 150 control steps; population 10, 30 children per
# generation, F 0.5, CR 0.9. policy: AnnPolicy gives ANN+RevDE.
paper: &paper
  n_timesteps: 150000
  policy: 'CpgPolicy'
  population_size: 10
  f: 0.5
  cr: 0.9

ModBot-Babya-v0: *paper
ModBot-Babyb-v0: *paper
ModBot-Blokky-v0: *paper
ModBot-Garrix-v0: *paper
ModBot-Gecko-v0: *paper
ModBot-Insect-v0: *paper
ModBot-Linkin-v0: *paper
ModBot-Longleg-v0: *paper
ModBot-Penguin-v0: *paper
ModBot-Pentapod-v0: *paper
ModBot-Queen-v0: *paper
ModBot-Salamander-v0: *paper
ModBot-Snake-v0: *paper
ModBot-Spider-v0: *paper
ModBot-Squarish-v0: *paper
ModBot-Stingray-v0: *paper
ModBot-Tinlicker-v0: *paper
ModBot-Turtle-v0: *paper
ModBot-Ww-v0: *paper
ModBot-Zappa-v0: *paper
